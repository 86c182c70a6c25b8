// The textured rung of the hypothesis ladder (docs/method.md, "Texture"):
// rd varies over the surface. The object's pixels are unwarped into a
// rectangular map by matching the surface's vertices, and each texel's rd is
// the least-squares reflectance of the pixels it covers for their irradiance,
//   rd_t = sum_p L_p S_p / sum_p S_p^2  (per channel, S = H / pi),
// the diffuse rung's correction applied per texel.
//
// The map's orientation is the spec's (docs/bundle_format.md, "Map
// orientation"): it follows the polygons' OBJ texture coordinates where they
// carry them; for a single planar quadrilateral without them, u runs from
// the first vertex to the second, v from the first to the fourth (bilinear
// in between), and the map's first row is v = 1. Any other object cannot be
// unwarped, and the rung is not tried for it.
//
// Resolution from the projected size: about kPixelsPerTexel pixels along
// each side of a texel, the smallest texel whose rd is still an average
// (of about four pixels, halving the noise) and which keeps the photo's
// resolution within a factor of two.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/scene.h"

namespace lumiere {

inline constexpr double kPixelsPerTexel = 2.0;
inline constexpr int kMaxTexels = 1024;  // per side

// How one object's surface maps to (u, v) in [0, 1]^2, and its texel grid.
struct TextureFrame {
  int object = -1;
  int width = 0, height = 0;               // texels
  bool quad = false;                       // the spec's rule for a quadrilateral; else texture coordinates
  std::array<Eigen::Vector3d, 4> corners;  // quad: its vertices, in order
  // Texture coordinates: each triangle's corners and their (u, v).
  std::vector<std::array<Eigen::Vector3d, 3>> triangles;
  std::vector<std::array<Eigen::Vector2d, 3>> triangle_uv;

  // (u, v) of a point on the surface; nullopt off it.
  std::optional<Eigen::Vector2d> Uv(const Eigen::Vector3d& point) const;
  // Row-major texel index (first row: v = 1).
  int Texel(const Eigen::Vector2d& uv) const;
};

// The frame of object `object` seen by the camera with `pixels` pixels, or
// nullopt with `why` (it has neither texture coordinates nor a single planar
// quadrilateral).
std::optional<TextureFrame> MakeTextureFrame(const Scene& scene, int object, const Camera& camera,
                                             const Rigid3d& cam_from_world, size_t pixels, std::string* why);

struct TextureMap {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3d> rd;                 // per texel; NaN where no pixel falls
  std::vector<int> count;                          // pixels per texel
  int seen = 0;                                    // texels with a pixel
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();  // over the seen texels
};

// The texel rd from pixels with their texel, radiance L and S = H / pi.
TextureMap FitTexture(const TextureFrame& frame, const std::vector<int>& texel,
                      const std::vector<Eigen::Vector3d>& L, const std::vector<Eigen::Vector3d>& S);

}  // namespace lumiere
