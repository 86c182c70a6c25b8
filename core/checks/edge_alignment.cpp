#include "core/checks/edge_alignment.h"

#include <algorithm>
#include <cmath>

#include "core/base/robust.h"

namespace lumiere {
namespace {

// At most this many contour pairs are scored (evenly strided): the offset is
// a mean over them, and a 640 x 480 room has about 20,000.
constexpr size_t kMaxPairs = 40000;
// Fewer pairs than this and the check is not made: a 50 x 50 object's
// outline. On room_diffuse scaled to 40 x 30 pixels (40 pairs) the offset
// came out 2.4 px for a true pose: too few edges to place it.
constexpr size_t kMinPairs = 200;

// Vertex of the parabola through (-1, a), (0, b), (1, c), within [-0.5, 0.5].
double Vertex(double a, double b, double c) {
  const double curvature = a - 2 * b + c;
  return curvature < 0 ? std::clamp(0.5 * (a - c) / curvature, -0.5, 0.5) : 0.0;
}

}  // namespace

double EdgeAlignment::Offset() const { return std::hypot(dx, dy); }

EdgeAlignment MeasureEdgeAlignment(const Image& photo, const IndexMap& map, int radius) {
  EdgeAlignment out;
  const int w = photo.width, h = photo.height;
  if (photo.channels < 3 || w != map.width || h != map.height || w <= 2 * radius + 2 || h <= 2 * radius + 2)
    return out;
  // Luminance, smoothed by a 5 x 5 binomial kernel (1 4 6 4 1, separable):
  // the photo's noise is then about a third, and a step's slope still peaks
  // where the step is (a box would flatten it over its width). Its log,
  // floored at a hundredth of the median (a dark pixel's log would weigh
  // noise without bound), so that a step counts by its contrast.
  std::vector<float> luminance(size_t(w) * h), row(size_t(w) * h);
  for (size_t i = 0; i < luminance.size(); ++i)
    luminance[i] = (photo.pixels[3 * i] + photo.pixels[3 * i + 1] + photo.pixels[3 * i + 2]) / 3.0f;
  const float kernel[5] = {1, 4, 6, 4, 1};
  for (int pass = 0; pass < 2; ++pass) {  // along x, then along y
    std::swap(luminance, row);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        float total = 0, weight = 0;
        for (int k = -2; k <= 2; ++k) {
          const int xx = pass == 0 ? x + k : x, yy = pass == 0 ? y : y + k;
          if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
          total += kernel[k + 2] * row[size_t(yy) * w + xx], weight += kernel[k + 2];
        }
        luminance[size_t(y) * w + x] = total / weight;
      }
  }
  std::vector<float> sorted = luminance;
  const float floor = std::max(1e-2f * Median(&sorted), 1e-12f);
  for (float& v : luminance) v = std::log(std::max(v, floor));

  // Contour pairs (a pixel and its right or lower neighbour seeing different
  // surfaces), far enough from the border for every offset.
  struct Pair {
    int x, y;
    bool horizontal;
  };
  std::vector<Pair> pairs;
  for (int y = radius; y < h - radius - 1; ++y)
    for (int x = radius; x < w - radius - 1; ++x) {
      // Against nothing (id 0: the photo there is whatever lies beyond the
      // model, often a dark void whose floored log is all noise) no pair.
      // Nor a tag's paper: its black square lies an eighth of the tag
      // inside the paper's outline, at far more contrast than the paper
      // against its wall, so the outline moved onto it would outscore the
      // true offset (at 320 x 240, tags of 30-40 px: 4-5 px off).
      auto counts = [](uint16_t v) { return v != 0 && v < kTagIndexBase; };
      const uint16_t id = map.at(x, y);
      if (!counts(id)) continue;
      if (map.at(x + 1, y) != id && counts(map.at(x + 1, y))) pairs.push_back({x, y, true});
      if (map.at(x, y + 1) != id && counts(map.at(x, y + 1))) pairs.push_back({x, y, false});
    }
  out.contour_pairs = pairs.size();
  if (pairs.size() < kMinPairs) return out;
  const size_t stride = (pairs.size() + kMaxPairs - 1) / kMaxPairs;

  const int side = 2 * radius + 1;
  std::vector<double> score(size_t(side) * side, 0.0);
  for (int sy = -radius; sy <= radius; ++sy)
    for (int sx = -radius; sx <= radius; ++sx) {
      double total = 0;
      size_t n = 0;
      for (size_t k = 0; k < pairs.size(); k += stride, ++n) {
        const Pair& p = pairs[k];
        const size_t a = size_t(p.y + sy) * w + (p.x + sx);
        const size_t b = p.horizontal ? a + 1 : a + w;
        total += std::abs(luminance[b] - luminance[a]);
      }
      score[size_t(sy + radius) * side + (sx + radius)] = total / double(n);
    }
  auto at = [&](int sx, int sy) { return score[size_t(sy + radius) * side + (sx + radius)]; };
  int bx = 0, by = 0;
  for (int sy = -radius; sy <= radius; ++sy)
    for (int sx = -radius; sx <= radius; ++sx)
      if (at(sx, sy) > at(bx, by)) bx = sx, by = sy;
  if (!(at(0, 0) > 0)) return out;
  out.measured = true;
  out.contrast_gain = at(bx, by) / at(0, 0);
  out.at_window = std::abs(bx) == radius || std::abs(by) == radius;
  out.dx = bx, out.dy = by;
  if (!out.at_window) {
    out.dx += Vertex(at(bx - 1, by), at(bx, by), at(bx + 1, by));
    out.dy += Vertex(at(bx, by - 1), at(bx, by), at(bx, by + 1));
  }
  return out;
}

}  // namespace lumiere
