#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/base/base64.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/base/text_file.h"
#include "core/io/display.h"
#include "core/io/image_io.h"
#include "export/exporters.h"
#include "export/textures.h"

namespace lumiere {

namespace fs = std::filesystem;

namespace {

std::string Triple(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s.precision(9);
  s << v.x() << " " << v.y() << " " << v.z();
  return s.str();
}

}  // namespace

void WriteObj(const Scene& scene, const std::vector<ExportMaterial>& materials, const fs::path& dir,
              const fs::path& path) {
  const fs::path mtl = fs::path(path).replace_extension(".mtl");
  std::ostringstream obj, m;
  obj.precision(9);
  obj << "# lumiere export: the recovered materials on the bundle's geometry\nmtllib "
      << mtl.filename().string() << "\n";
  m << "# lumiere export (docs/export.md): Kd = rd, Ks = rs (linear), Ns = 2 / alpha^2 - 2 capped at "
    << kMaxPhongExponent
    << " (Walter et al. 2007),\n# illum 3 for mirror lobes, Ke for emitters, map_Kd the rd map\n";
  for (const auto& p : scene.positions) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  int vt_count = 0;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    const ExportMaterial& mat = materials[o];
    const MapSource map = MapOf(dir, mat);
    const bool textured = !map.path.empty() && ObjectHasUv(scene, object);
    obj << "o " << object.name << "\nusemtl " << object.name << "_lumiere\n";
    for (const Polygon& p : object.polygons) {
      // Each textured polygon writes its own corners' vt (no sharing: the
      // quads without OBJ texcoords get the spec's layout).
      const auto uv = textured ? PolygonUv(scene, p) : std::nullopt;
      if (uv)
        for (const Eigen::Vector2d& t : *uv) obj << "vt " << t.x() << " " << t.y() << "\n";
      obj << "f";
      for (size_t i = 0; i < p.position.size(); ++i) {
        obj << " " << p.position[i] + 1;
        if (uv) obj << "/" << vt_count + int(i) + 1;
      }
      obj << "\n";
      if (uv) vt_count += int(uv->size());
    }
    const MtlMapping t = MapToMtl(mat);
    m << "newmtl " << object.name << "_lumiere\n# model " << ModelName(mat.model) << "\nKd " << Triple(t.kd)
      << "\nKs " << Triple(t.ks) << "\n";
    if (mat.HasSpecular()) m << "Ns " << t.ns << "\n";
    m << "illum " << t.illum << "\n";
    if (mat.Ke.maxCoeff() > 0) m << "Ke " << Triple(mat.Ke) << "\n";
    if (textured) {
      std::error_code ec;
      fs::path rel = fs::relative(fs::absolute(map.path), fs::absolute(mtl).parent_path(), ec);
      if (ec || rel.empty()) rel = fs::absolute(map.path);
      m << "map_Kd " << rel.generic_string() << "\n";
    }
  }
  WriteFileAtomic(mtl, m.str());
  WriteFileAtomic(path, obj.str());
}

std::string JsonExport(const std::vector<ExportMaterial>& materials, const Scene& scene,
                       const std::string& file) {
  nlohmann::json objects = nlohmann::json::object();
  for (size_t o = 0; o < scene.objects.size(); ++o)
    objects[scene.objects[o].name] = MaterialJson(materials[o]);
  return ToJsonText({{"lumiere_export", {{"materials", file}, {"mappings", "docs/export.md"}}},
                     {"objects", objects}},
                    1) +
         "\n";
}

}  // namespace lumiere
