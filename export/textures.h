// What the exporters share: the rd map a material names, texture
// coordinates of the polygons, and PNG encodings of linear maps.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/scene.h"
#include "core/io/image.h"
#include "export/export_material.h"

namespace lumiere {

// A material's rd map as materials.json names it (relative to the recover
// folder `dir`); "" when none.
struct MapSource {
  std::filesystem::path path;
  std::string shown;
};
MapSource MapOf(const std::filesystem::path& dir, const ExportMaterial& m);

// Linear [0, 1] RGB -> sRGB-encoded RGBA for an 8-bit PNG; texels not seen
// (NaN) become transparent (alpha 0) when `keep_unseen`, else `fill`.
Image SrgbRgba(const Image& linear, bool keep_unseen, const Eigen::Vector3d& fill);

// The bytes of a PNG of `image` (written through the core writer to a
// temporary file, which is removed).
std::string PngBytes(const Image& image);

// OBJ texture coordinates (u, v), (0, 0) at the image's bottom-left, of each
// corner of `polygon`: its own, or for a planar quadrilateral without them
// the spec's layout (first vertex bottom-left, then bottom-right, top-right,
// top-left); nullopt when it has neither.
std::optional<std::vector<Eigen::Vector2d>> PolygonUv(const Scene& scene, const Polygon& polygon);

// Whether every polygon of `object` has texture coordinates (PolygonUv).
bool ObjectHasUv(const Scene& scene, const Object& object);

}  // namespace lumiere
