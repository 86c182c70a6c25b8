#include "calib/photometric.h"

#include <cmath>

#include "core/index_map.h"

namespace lumiere {

PhotometricReference TagPaperReference(const Bundle& bundle, const BundleRegistration& r,
                                       const std::vector<uint8_t>& saturated) {
  PhotometricReference ref;
  if (!bundle.tags || !bundle.tags->paper_albedo) return ref;
  const PaperAlbedo albedo = *bundle.tags->paper_albedo;
  const Camera& camera = r.registration.camera;
  const Rigid3d world_from_cam = r.registration.cam_from_world.Inverse();
  const IndexMap& map = r.index_map;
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
    for (int y = 0; y + 1 < map.height; ++y)
      for (int x = 0; x + 1 < map.width; ++x) {
        const size_t i = size_t(y) * map.width + x;
        if (map.ids[i] != value || saturated[i]) continue;
        Eigen::Vector2d c, cx, cy;
        if (!cells(x, y, &c) || !cells(x + 1, y, &cx) || !cells(x, y + 1, &cy)) continue;
        const double footprint = std::max((cx - c).norm(), (cy - c).norm());  // cells per pixel
        const double margin = (0.5 + r.registration.rms_px) * footprint;
        const int col = int(std::floor(c.x())), row = int(std::floor(c.y()));
        if (col < 0 || row < 0 || col >= bitmap.cells.width || row >= bitmap.cells.height) continue;
        const double fx = c.x() - col, fy = c.y() - row;
        if (fx < margin || fx > 1 - margin || fy < margin || fy > 1 - margin) continue;
        ref.pixels.push_back(i);
        ref.albedo.push_back(bitmap.cells.at(col, row) > 127 ? albedo.white : albedo.black);
        ref.tag.push_back(tag->id);
      }
  }
  return ref;
}

}  // namespace lumiere
