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
#include "core/base/output_folder.h"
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

// An object's name on an `o`, `usemtl` or `newmtl` line: control
// characters (a newline would start a statement of its own) as '_'.
std::string ObjName(const std::string& name) {
  std::string out = name;
  for (char& c : out)
    if ((unsigned char)c < 0x20 || c == 0x7f) c = '_';
  return out;
}

// A textured object's rd map, read before anything is written.
struct PendingMap {
  size_t object = 0;
  std::string stem;
  Image linear;
  size_t unseen = 0;
};

}  // namespace

// The MTL's lines of one material (MapToMtl).
std::string MtlLines(const std::string& name, const ExportMaterial& mat) {
  const MtlMapping t = MapToMtl(mat);
  std::ostringstream m;
  m.precision(9);
  m << "newmtl " << name << "\n# model " << ModelName(mat.model) << "\nKd " << Triple(t.kd) << "\nKa "
    << Triple(t.ka) << "\n";
  if (t.ks.maxCoeff() > 0) m << "Ks " << Triple(t.ks) << "\n";
  if (t.ns >= 0) m << "Ns " << t.ns << "\n";
  m << "Pr " << t.roughness << "\nPm " << t.metallic << "\nillum " << t.illum << "\n";
  if (mat.Ke.maxCoeff() > 0) m << "Ke " << Triple(mat.Ke) << "\n";
  return m.str();
}

ObjExport WriteObj(const Scene& scene, const std::vector<ExportMaterial>& materials, const fs::path& dir,
                   const fs::path& path, const std::vector<fs::path>& inputs) {
  const fs::path mtl = fs::path(path).replace_extension(".mtl");
  ObjExport result;
  // The maps' names, each checked against the inputs before anything is written.
  std::vector<std::string> stems(scene.objects.size());
  std::set<std::string> names;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    if (MapOf(dir, materials[o]).path.empty() || !ObjectHasUv(scene, scene.objects[o])) continue;
    stems[o] = path.stem().string() + "_" + SafeFileName(scene.objects[o].name, &names) + "_rd";
    for (const char* extension : {".png", ".exr"})
      CheckOutputFile("--out", path.parent_path() / (stems[o] + extension), inputs);
  }
  // Every map read (and its unseen texels counted) before anything is written.
  std::vector<PendingMap> pending;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    if (stems[o].empty()) continue;
    const MapSource map = MapOf(dir, materials[o]);
    PendingMap p{o, stems[o], ReadImageRgb(map.path, map.shown), 0};
    for (int y = 0; y < p.linear.height; ++y)
      for (int x = 0; x < p.linear.width; ++x)
        for (int c = 0; c < 3; ++c)
          if (!std::isfinite(p.linear.at(x, y, c))) {
            ++p.unseen;
            break;
          }
    pending.push_back(std::move(p));
  }
  std::ostringstream obj, m;
  obj.precision(9);
  obj << "# lumiere export: the recovered materials on the bundle's geometry (+Z up, metres)\nmtllib "
      << mtl.filename().string() << "\n";
  m << "# lumiere export (docs/export.md): written for Blender's OBJ importers, which read Kd as the base\n"
       "# colour, mean(Ka) as metallic, mean(Ks) as Specular (F0 = 0.08 Specular) and Ns as roughness\n"
       "# 1 - sqrt(Ns / 1000); Pr and Pm repeat roughness and metallic. Ke is radiance.\n";
  for (const auto& p : scene.positions) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  int vt_count = 0;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    const bool textured = !stems[o].empty();
    const std::string name = ObjName(object.name);
    obj << "o " << name << "\nusemtl " << name << "_lumiere\n";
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
    m << MtlLines(name + "_lumiere", materials[o]);
    if (textured) m << "map_Kd " << stems[o] << ".png\n";
  }
  // Beside the OBJ: each rd map as an opaque 8-bit sRGB PNG (what OBJ viewers
  // read; unseen texels take the mean rd, as in the glTF) and the linear EXR
  // as recovered (unseen texels NaN); then the MTL and the OBJ.
  MakeParentFolder("--out", path);
  for (const PendingMap& p : pending) {
    const Object& object = scene.objects[p.object];
    const fs::path png = path.parent_path() / (p.stem + ".png"), exr = path.parent_path() / (p.stem + ".exr");
    WriteImage(png, SrgbRgba(p.linear, false, materials[p.object].rd));
    WriteImage(exr, p.linear, true,
               LumiereMetadata("the diffuse reflectance rd (R G B) of object '" + object.name +
                                   "', NaN where no pixel saw the texel",
                               kReflectanceUnits));
    result.written.push_back(png);
    result.written.push_back(exr);
    result.maps.push_back({object.name, png.filename().string(), exr.filename().string(), p.unseen});
  }
  WriteFileAtomic(mtl, m.str());
  WriteFileAtomic(path, obj.str());
  result.written.insert(result.written.begin(), {path, mtl});
  return result;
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
