#include "calib/photometric.h"

#include <algorithm>
#include <cmath>

#include "core/render/index_map.h"

namespace lumiere {
namespace {

// Whether the bitmap is of one colour (`white` or not) over the square of
// half side `margin` (cells) about `c`: sampled at most half a cell apart,
// so that no cell inside it is stepped over.
bool OneColour(const TagBitmap& bitmap, const Eigen::Vector2d& c, double margin, int white) {
  const int steps = std::max(2, int(std::ceil(4 * margin)));
  for (int a = 0; a <= steps; ++a)
    for (int b = 0; b <= steps; ++b) {
      const double dx = margin * (2.0 * a / steps - 1), dy = margin * (2.0 * b / steps - 1);
      const int col = int(std::floor(c.x() + dx)), row = int(std::floor(c.y() + dy));
      if (col < 0 || row < 0 || col >= bitmap.cells.width || row >= bitmap.cells.height) return false;
      if ((bitmap.cells.at(col, row) > 127) != bool(white)) return false;
    }
  return true;
}

}  // namespace

PhotometricReference TagPaperReference(const Bundle& bundle, const BundleRegistration& r,
                                       const std::vector<uint8_t>& clipped_pixels,
                                       std::vector<uint8_t>* cell_colour) {
  PhotometricReference ref;
  if (cell_colour) cell_colour->assign(r.index_map.ids.size(), kNoCellColour);
  if (!bundle.tags || !bundle.tags->paper_albedo) return ref;
  const PaperAlbedo albedo = *bundle.tags->paper_albedo;
  const Camera& camera = r.registration.camera;
  const Rigid3d world_from_cam = r.registration.cam_from_world.Inverse();
  const IndexMap& map = r.index_map;
  const double blur_px = r.blur ? r.blur->sigma_px : 0.0;
  for (const TagFit& fit : r.registration.tags) {
    const Tag* tag = bundle.tags->Find(fit.id);
    if (!fit.used || !tag) continue;
    const TagBitmap bitmap = DrawTag(bundle.tags->family, tag->id);
    const double border = (bitmap.cells.width - bitmap.black_square_cells) / 2.0;
    const Eigen::Vector3d c0 = tag->corners[0];
    const Eigen::Vector3d ex = (tag->corners[1] - c0) / tag->size, ey = (tag->corners[3] - c0) / tag->size;
    const Eigen::Vector3d normal = tag->Normal();
    // The tag-plane point a pixel centre sees, in cells (column, row from the top).
    auto cells = [&](double x, double y, Eigen::Vector2d* out) {
      const auto ray = camera.Unproject({x, y});
      if (!ray) return false;
      const Eigen::Vector3d d = world_from_cam.R * *ray;
      const double denominator = d.dot(normal);
      if (std::abs(denominator) < 1e-12) return false;
      const Eigen::Vector3d p = world_from_cam.t + (c0 - world_from_cam.t).dot(normal) / denominator * d;
      const double a = (p - c0).dot(ex) / tag->size, b = (p - c0).dot(ey) / tag->size;
      *out = {border + a * bitmap.black_square_cells, border + (1 - b) * bitmap.black_square_cells};
      return true;
    };
    const uint16_t value = uint16_t(kTagIndexBase + tag->id);
    // Per albedo (black, white): the tag's unclipped pixels of it, and how
    // many are clipped. Where more than kPaperClippedShare are, those left
    // are the ones something darkens: none is kept.
    std::vector<size_t> kept[2];
    size_t clipped[2] = {0, 0};
    for (int y = 0; y + 1 < map.height; ++y)
      for (int x = 0; x + 1 < map.width; ++x) {
        const size_t i = size_t(y) * map.width + x;
        if (map.ids[i] != value) continue;
        Eigen::Vector2d c, cx, cy;
        if (!cells(x, y, &c) || !cells(x + 1, y, &cx) || !cells(x, y + 1, &cy)) continue;
        const double footprint = std::max((cx - c).norm(), (cy - c).norm());  // cells per pixel
        const double margin = (0.5 + r.registration.rms_px + kPaperBlurSigmas * blur_px) * footprint;
        const int col = int(std::floor(c.x())), row = int(std::floor(c.y()));
        if (col < 0 || row < 0 || col >= bitmap.cells.width || row >= bitmap.cells.height) continue;
        const int white = bitmap.cells.at(col, row) > 127;
        // One colour about it, across cells of that colour too (the coding
        // test asks what the block holds, not which cell).
        if (cell_colour && OneColour(bitmap, c, margin, white))
          (*cell_colour)[i] = white ? kWhiteCell : kBlackCell;
        const double fx = c.x() - col, fy = c.y() - row;
        if (fx < margin || fx > 1 - margin || fy < margin || fy > 1 - margin) continue;
        if (clipped_pixels[i])
          ++clipped[white];
        else
          kept[white].push_back(i);
      }
    for (int white = 0; white < 2; ++white)
      if (double(clipped[white]) <= kPaperClippedShare * double(clipped[white] + kept[white].size()))
        for (size_t i : kept[white]) {
          ref.pixels.push_back(i);
          ref.albedo.push_back(white ? albedo.white : albedo.black);
          ref.tag.push_back(tag->id);
        }
  }
  ref.source = "the tags' paper (paper_albedo)";
  return ref;
}

PhotometricReference PaperInWholeBlocks(const PhotometricReference& paper,
                                        const std::vector<uint8_t>& cell_colour, const IndexMap& map,
                                        int block) {
  if (!paper.emission.empty()) return paper;
  // Per block (aligned to the image's origin): whether every pixel of it
  // is of one cell colour on one tag.
  const int columns = (map.width + block - 1) / block, rows = (map.height + block - 1) / block;
  std::vector<uint8_t> whole(size_t(columns) * rows, 1);
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x) {
      const size_t i = size_t(y) * map.width + x;
      const size_t first = size_t(y / block * block) * map.width + x / block * block;
      if (cell_colour[i] == kNoCellColour || cell_colour[i] != cell_colour[first] ||
          map.ids[i] != map.ids[first])
        whole[size_t(y / block) * columns + x / block] = 0;
    }
  PhotometricReference out;
  out.source = paper.source;
  for (size_t k = 0; k < paper.pixels.size(); ++k) {
    const size_t i = paper.pixels[k];
    const int x = int(i % map.width), y = int(i / map.width);
    if (!whole[size_t(y / block) * columns + x / block]) continue;
    out.pixels.push_back(i);
    out.albedo.push_back(paper.albedo[k]);
    out.tag.push_back(paper.tag[k]);
  }
  return out;
}

PhotometricReference EmitterReference(const Bundle& bundle, const BundleRegistration& r,
                                      const std::vector<uint8_t>& saturated, std::string* why_not) {
  PhotometricReference ref;
  std::string names, refused;
  const Scene& scene = bundle.scene;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    if (!scene.ObjectEmits(object)) continue;
    const Material* material = object.polygons.empty() ? nullptr : scene.MaterialOf(object.polygons[0]);
    if (!material || material->ke_unknown) {
      refused += "; " + object.name + ": Ke unknown";
      continue;
    }
    std::vector<size_t> pixels;
    size_t clipped = 0;
    for (size_t i = 0; i < r.index_map.ids.size(); ++i) {
      if (r.index_map.ids[i] != uint16_t(o + 1) || !r.mask.usable[i]) continue;
      if (saturated[i])
        ++clipped;
      else
        pixels.push_back(i);
    }
    if (pixels.size() < kMinEmitterPixels) {
      refused += "; " + object.name + ": " + std::to_string(pixels.size()) + " usable unsaturated pixels (" +
                 std::to_string(clipped) + " saturated), fewer than " + std::to_string(kMinEmitterPixels);
      continue;
    }
    for (size_t i : pixels) {
      ref.pixels.push_back(i);
      ref.albedo.push_back(0.5);
      ref.tag.push_back(kEmitterReference);
      ref.emission.push_back(material->Ke);
    }
    names += (names.empty() ? "" : ", ") + object.name;
  }
  ref.source = "the visible emitter(s) of known Ke (" + names + ")";
  if (why_not) *why_not = refused.empty() ? "no emitter in the model" : refused.substr(2);
  return ref;
}

}  // namespace lumiere
