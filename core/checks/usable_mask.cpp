#include "core/checks/usable_mask.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <stdexcept>

namespace lumiere {

int ContourRadius(double rms_px) { return 1 + int(std::ceil(2.0 * std::max(0.0, rms_px))); }

UsableMask ComputeUsableMask(const IndexMap& map, const UsableMaskOptions& options) {
  const int w = map.width, h = map.height;
  const size_t n = size_t(w) * h;
  // Distance (in 4-connected steps, a city-block metric) to the nearest
  // contour pixel, by breadth-first search from every contour pixel.
  std::vector<int> distance(n, -1);
  std::deque<size_t> queue;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint16_t id = map.at(x, y);
      const bool contour = (x > 0 && map.at(x - 1, y) != id) || (x + 1 < w && map.at(x + 1, y) != id) ||
                           (y > 0 && map.at(x, y - 1) != id) || (y + 1 < h && map.at(x, y + 1) != id);
      if (contour) {
        distance[size_t(y) * w + x] = 0;
        queue.push_back(size_t(y) * w + x);
      }
    }
  while (!queue.empty()) {
    const size_t i = queue.front();
    queue.pop_front();
    if (distance[i] >= options.radius) continue;
    const int x = int(i % w), y = int(i / w);
    const int dx[4] = {-1, 1, 0, 0}, dy[4] = {0, 0, -1, 1};
    for (int k = 0; k < 4; ++k) {
      const int nx = x + dx[k], ny = y + dy[k];
      if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
      const size_t j = size_t(ny) * w + nx;
      if (distance[j] < 0) distance[j] = distance[i] + 1, queue.push_back(j);
    }
  }
  UsableMask out;
  out.usable.assign(n, 0);
  std::map<uint16_t, size_t> kept, total;
  for (size_t i = 0; i < n; ++i) {
    if (map.ids[i] == 0 || !map.front[i]) continue;
    ++total[map.ids[i]];
    if (distance[i] < 0 || distance[i] >= options.radius) ++kept[map.ids[i]];
  }
  for (const auto& [id, count] : total)
    if (kept[id] < options.min_pixels) out.unthickened.push_back(id);
  for (size_t i = 0; i < n; ++i) {
    if (map.ids[i] == 0 || !map.front[i]) continue;
    const bool thin =
        std::find(out.unthickened.begin(), out.unthickened.end(), map.ids[i]) != out.unthickened.end();
    out.usable[i] = thin || distance[i] < 0 || distance[i] >= options.radius;
  }
  return out;
}

namespace {

// Sets `mark` in `out` on every pixel of each block (aligned to the image's
// origin) that `hit` finds in: hit(x, y, x0, y0) for each pixel (x, y) of
// the block and a pixel around it (the decoder's chroma upsampling blends
// across block borders), (x0, y0) the first of them.
template <class Hit>
void MarkBlocks(int w, int h, int block, const Hit& hit, uint8_t mark, std::vector<uint8_t>* out) {
  for (int by = 0; by < h; by += block)
    for (int bx = 0; bx < w; bx += block) {
      const int x0 = std::max(bx - 1, 0), y0 = std::max(by - 1, 0);
      const int x1 = std::min(bx + block + 1, w), y1 = std::min(by + block + 1, h);
      bool found = false;
      for (int y = y0; y < y1 && !found; ++y)
        for (int x = x0; x < x1 && !found; ++x) found = hit(x, y, x0, y0);
      if (!found) continue;
      for (int y = by; y < std::min(by + block, h); ++y)
        for (int x = bx; x < std::min(bx + block, w); ++x) (*out)[size_t(y) * w + x] = mark;
    }
}

}  // namespace

size_t DropCompressionBlocks(const IndexMap& map, int block, size_t min_pixels,
                             std::vector<uint8_t>* usable) {
  const int w = map.width, h = map.height;
  std::vector<uint8_t> kept = *usable;
  // One index value over the block, or it is dropped.
  MarkBlocks(
      w, h, block, [&](int x, int y, int x0, int y0) { return map.at(x, y) != map.at(x0, y0); }, 0, &kept);
  // An object the blocks would leave with fewer than min_pixels keeps its
  // pixels: too small to measure either way, it is not made unobserved here.
  std::map<uint16_t, size_t> after;
  for (size_t i = 0; i < kept.size(); ++i)
    if (kept[i]) ++after[map.ids[i]];
  size_t dropped = 0;
  for (size_t i = 0; i < kept.size(); ++i)
    if ((*usable)[i] && !kept[i] && after[map.ids[i]] >= min_pixels) (*usable)[i] = 0, ++dropped;
  return dropped;
}

std::vector<uint8_t> ClippedBlocks(const std::vector<uint8_t>& saturated, const Image& codes, double ceiling,
                                   int block) {
  if (saturated.size() != size_t(codes.width) * codes.height)
    throw std::invalid_argument("ClippedBlocks: the saturated mask is not the image's size");
  const int w = codes.width;
  std::vector<uint8_t> near(saturated.size(), 0);
  MarkBlocks(
      w, codes.height, block, [&](int x, int y, int, int) { return saturated[size_t(y) * w + x] != 0; }, 1,
      &near);
  std::vector<uint8_t> out = saturated;
  for (size_t i = 0; i < out.size(); ++i) {
    if (!near[i]) continue;
    float brightest = 0;
    for (int c = 0; c < codes.channels; ++c)
      brightest = std::max(brightest, codes.pixels[i * codes.channels + c]);
    if (brightest >= ceiling - kJpegClipMargin) out[i] = 1;
  }
  return out;
}

}  // namespace lumiere
