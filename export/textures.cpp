#include "export/textures.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/base/text_file.h"
#include "core/io/display.h"
#include "core/io/image_io.h"

namespace lumiere {

namespace fs = std::filesystem;

MapSource MapOf(const fs::path& dir, const ExportMaterial& m) {
  if (m.map.empty()) return {};
  fs::path p(m.map);
  if (p.is_relative()) p = dir / p;
  return {p, m.map};
}

Image SrgbRgba(const Image& linear, bool keep_unseen, const Eigen::Vector3d& fill) {
  Image out(linear.width, linear.height, 4, 1.f);
  for (int y = 0; y < linear.height; ++y)
    for (int x = 0; x < linear.width; ++x) {
      const bool seen = std::isfinite(linear.at(x, y, 0)) && std::isfinite(linear.at(x, y, 1)) &&
                        std::isfinite(linear.at(x, y, 2));
      for (int c = 0; c < 3; ++c)
        out.at(x, y, c) = float(SrgbEncode(seen ? linear.at(x, y, c) : keep_unseen ? 0.0 : fill[c]));
      if (!seen && keep_unseen) out.at(x, y, 3) = 0.f;
    }
  return out;
}

std::string PngBytes(const Image& image) {
  const fs::path tmp = fs::temp_directory_path() / ("lumiere-export-" + std::to_string(getpid()) + ".png");
  WriteImage(tmp, image);
  std::string bytes = ReadTextFile(tmp, tmp.string());
  std::error_code ec;
  fs::remove(tmp, ec);
  return bytes;
}

std::optional<std::vector<Eigen::Vector2d>> PolygonUv(const Scene& scene, const Polygon& polygon) {
  if (polygon.HasTexcoords()) {
    std::vector<Eigen::Vector2d> uv;
    for (int t : polygon.texcoord) uv.push_back(scene.texcoords[t]);
    return uv;
  }
  if (polygon.position.size() == 4 && polygon.planar)
    return std::vector<Eigen::Vector2d>{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  return std::nullopt;
}

bool ObjectHasUv(const Scene& scene, const Object& object) {
  for (const Polygon& p : object.polygons)
    if (!PolygonUv(scene, p)) return false;
  return !object.polygons.empty();
}

}  // namespace lumiere
