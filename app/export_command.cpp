// `lumiere export DIR --format gltf|obj|json|maps --out PATH`: the recovered
// materials on the bundle's geometry, for renderers, engines and AR.
//
// glTF 2.0 (one self-contained .gltf, buffers and textures as data URIs):
// one mesh and one material per object, mapped by MapToGltf
// (export_material.h): metallic-roughness, KHR_materials_specular for the
// specular lobe's F0, KHR_materials_anisotropy (with a TANGENT attribute) for
// anisotropic Ward, baseColorTexture for textured objects; emitters
// emissiveFactor = Ke / max(Ke) with KHR_materials_emissive_strength =
// max(Ke); lumiere's model, error and reliability in the material's extras.
// OBJ + MTL: Kd, Ks, Ns, illum by MapToMtl, Ke for emitters, map_Kd (with
// the object's texture coordinates) for objects whose entry names a map.
// json: one entry per object, the model's parameters and both mappings.
// maps: per object NAME_rd/_rs/_alpha... as linear EXR and sRGB PNG.
// docs/export.md gives every mapping with its source and what it loses.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "app/commands.h"
#include "app/export_material.h"
#include "app/output.h"
#include "core/base64.h"
#include "core/bundle.h"
#include "core/display.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/json_field.h"
#include "core/text_file.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

// A material's rd map as materials.json names it (relative to the recover
// folder `dir`); "" when none.
struct MapSource {
  fs::path path;
  std::string shown;
};
MapSource MapOf(const fs::path& dir, const ExportMaterial& m) {
  if (m.map.empty()) return {};
  fs::path p(m.map);
  if (p.is_relative()) p = dir / p;
  return {p, m.map};
}

// Linear [0, 1] RGB -> sRGB-encoded RGBA for an 8-bit PNG; texels not seen
// (NaN) become transparent (alpha 0) when `keep_unseen`, else `fill`.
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

// The bytes of a PNG of `image` (written through the core writer to a
// temporary file, which is removed).
std::string PngBytes(const Image& image) {
  const fs::path tmp = fs::temp_directory_path() / ("lumiere-export-" + std::to_string(getpid()) + ".png");
  WriteImage(tmp, image);
  std::string bytes = ReadTextFile(tmp, tmp.string());
  std::error_code ec;
  fs::remove(tmp, ec);
  return bytes;
}

// OBJ texture coordinates (u, v), (0, 0) at the image's bottom-left, of each
// corner of `polygon`: its own, or for a planar quadrilateral without them
// the spec's layout (first vertex bottom-left, then bottom-right, top-right,
// top-left); nullopt when it has neither.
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

std::string Gltf(const Scene& scene, const std::vector<ExportMaterial>& materials, const fs::path& dir) {
  using nlohmann::json;
  std::string buffer;
  json buffer_views = json::array(), accessors = json::array(), meshes = json::array(), nodes = json::array();
  json gltf_materials = json::array(), images = json::array(), textures = json::array();
  std::set<std::string> used;
  auto append = [&](const std::vector<float>& data, int components, const char* type, int target) {
    while (buffer.size() % 4) buffer.push_back('\0');
    const size_t offset = buffer.size(), bytes = data.size() * 4;
    buffer.append(reinterpret_cast<const char*>(data.data()), bytes);
    buffer_views.push_back(
        {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}, {"target", target}});
    accessors.push_back({{"bufferView", buffer_views.size() - 1},
                         {"componentType", 5126},
                         {"count", data.size() / components},
                         {"type", type}});
    return accessors.size() - 1;
  };
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    const ExportMaterial& m = materials[o];
    const GltfMapping g = MapToGltf(m);
    const MapSource map = MapOf(dir, m);
    const bool textured = !map.path.empty() && ObjectHasUv(scene, object);
    // Flat shading: three vertices of its own per triangle, with its normal
    // (and, where needed, its tangent and texture coordinates).
    std::vector<float> positions, normals, tangents, uvs;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
    for (const Triangle& t : object.triangles) {
      const Eigen::Vector3d n = (scene.positions[t.v[1]] - scene.positions[t.v[0]])
                                    .cross(scene.positions[t.v[2]] - scene.positions[t.v[0]])
                                    .normalized();
      Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();
      if (g.anisotropy) {
        // The direction projected onto the triangle's plane; the rougher axis
        // is it or n x it (glTF's bitangent is n x tangent, w = 1).
        Eigen::Vector3d x = g.direction - g.direction.dot(n) * n;
        if (x.norm() < 1e-6) x = n.unitOrthogonal();
        x.normalize();
        tangent = g.rougher_along_direction ? x : Eigen::Vector3d(n.cross(x));
      }
      const Polygon& polygon = object.polygons[t.polygon];
      const auto corner_uv = textured ? PolygonUv(scene, polygon) : std::nullopt;
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3f p = scene.positions[t.v[k]].cast<float>();
        lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        positions.insert(positions.end(), {p.x(), p.y(), p.z()});
        normals.insert(normals.end(), {float(n.x()), float(n.y()), float(n.z())});
        if (g.anisotropy)
          tangents.insert(tangents.end(), {float(tangent.x()), float(tangent.y()), float(tangent.z()), 1.f});
        if (corner_uv) {
          size_t c = 0;
          while (c + 1 < polygon.position.size() && polygon.position[c] != t.v[k]) ++c;
          // glTF's (0, 0) is the image's top-left, OBJ's its bottom-left.
          uvs.insert(uvs.end(), {float((*corner_uv)[c].x()), float(1 - (*corner_uv)[c].y())});
        }
      }
    }
    json attributes;
    attributes["POSITION"] = append(positions, 3, "VEC3", 34962);
    accessors.back()["min"] = {lo.x(), lo.y(), lo.z()};
    accessors.back()["max"] = {hi.x(), hi.y(), hi.z()};
    attributes["NORMAL"] = append(normals, 3, "VEC3", 34962);
    if (g.anisotropy) attributes["TANGENT"] = append(tangents, 4, "VEC4", 34962);
    if (textured) attributes["TEXCOORD_0"] = append(uvs, 2, "VEC2", 34962);
    meshes.push_back(
        {{"name", object.name}, {"primitives", {{{"attributes", attributes}, {"material", o}}}}});
    nodes.push_back({{"name", object.name}, {"mesh", o}});

    json pbr = {{"baseColorFactor", {g.base_color.x(), g.base_color.y(), g.base_color.z(), 1.0}},
                {"metallicFactor", g.metallic},
                {"roughnessFactor", g.roughness}};
    json material = {{"name", object.name}, {"pbrMetallicRoughness", pbr}, {"extras", m.extras}};
    json extensions = json::object();
    if (textured) {
      // glTF's baseColorTexture is sRGB-encoded and multiplies baseColorFactor;
      // unseen texels (NaN) take the object's mean rd.
      const Image linear = ReadImageRgb(map.path, map.shown);
      images.push_back({{"name", object.name + "_rd"},
                        {"uri", "data:image/png;base64," + Base64(PngBytes(SrgbRgba(linear, false, m.rd)))}});
      textures.push_back({{"source", images.size() - 1}});
      material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", textures.size() - 1}};
      material["pbrMetallicRoughness"]["baseColorFactor"] = {1.0, 1.0, 1.0, 1.0};
    }
    if (g.specular) {
      extensions["KHR_materials_specular"] = {
          {"specularFactor", g.specular_factor},
          {"specularColorFactor", {g.specular_color.x(), g.specular_color.y(), g.specular_color.z()}}};
    }
    if (g.anisotropy)
      extensions["KHR_materials_anisotropy"] = {{"anisotropyStrength", g.anisotropy_strength},
                                                {"anisotropyRotation", 0.0}};
    if (m.Ke.maxCoeff() > 0) {
      const double peak = m.Ke.maxCoeff();
      material["emissiveFactor"] = {m.Ke.x() / peak, m.Ke.y() / peak, m.Ke.z() / peak};
      if (peak > 1) extensions["KHR_materials_emissive_strength"] = {{"emissiveStrength", peak}};
    }
    for (const auto& [name, value] : extensions.items()) used.insert(name);
    if (!extensions.empty()) material["extensions"] = extensions;
    gltf_materials.push_back(material);
  }
  json scene_nodes = json::array();
  for (size_t i = 0; i < nodes.size(); ++i) scene_nodes.push_back(i);
  json out = {
      {"asset", {{"version", "2.0"}, {"generator", "lumiere"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", scene_nodes}}}},
      {"nodes", nodes},
      {"meshes", meshes},
      {"materials", gltf_materials},
      {"accessors", accessors},
      {"bufferViews", buffer_views},
      {"buffers",
       {{{"byteLength", buffer.size()}, {"uri", "data:application/octet-stream;base64," + Base64(buffer)}}}}};
  if (!images.empty()) {
    out["images"] = images;
    out["textures"] = textures;
  }
  // Optional extensions only (extensionsUsed, not extensionsRequired): a
  // viewer without them still shows the metallic-roughness material.
  if (!used.empty()) out["extensionsUsed"] = used;
  return ToJsonText(out, 1) + "\n";
}

std::string Triple(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s.precision(9);
  s << v.x() << " " << v.y() << " " << v.z();
  return s.str();
}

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
    m << "newmtl " << object.name << "_lumiere\n# model " << mat.model << "\nKd " << Triple(t.kd) << "\nKs "
      << Triple(t.ks) << "\n";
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

// A file-name-safe form of an object name: bytes other than [A-Za-z0-9._-]
// become '_'.
std::string SafeName(const std::string& name) {
  std::string s = name;
  for (char& c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) c = '_';
  return s;
}

// maps/: per object, NAME_P.exr (linear float) and NAME_P.png for each of
// its parameters P: rd (sRGB-encoded PNG), rs (sRGB-encoded), alpha or
// alpha_x and alpha_y (a grey PNG of the value itself: a roughness is not a
// colour). Untextured objects get constant size x size maps; a textured one
// its rd map (unseen texels NaN in the EXR, transparent in the PNG).
// Emitters and unobserved objects have no reflectance: none. maps.json lists
// the files per object.
void WriteMaps(const Scene& scene, const std::vector<ExportMaterial>& materials, const fs::path& dir,
               const fs::path& out, int size) {
  StagedDir staged(out);
  nlohmann::json index = nlohmann::json::object();
  std::set<std::string> names;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const ExportMaterial& m = materials[o];
    if (m.model == "emitter" || m.model == "unobserved") continue;
    std::string base = SafeName(scene.objects[o].name);
    while (!names.insert(base).second) base += "_";
    nlohmann::json files = nlohmann::json::object();
    auto write = [&](const std::string& what, const Image& linear, bool colour) {
      const std::string stem = base + "_" + what;
      WriteImage(staged.path() / (stem + ".exr"), linear, true);
      Image png = colour ? SrgbRgba(linear, true, Eigen::Vector3d::Zero()) : linear;
      if (!colour)
        for (float& v : png.pixels) v = std::isfinite(v) ? std::clamp(v, 0.f, 1.f) : 0.f;
      WriteImage(staged.path() / (stem + ".png"), png);
      files[what] = {stem + ".exr", stem + ".png"};
    };
    auto constant = [&](const Eigen::Vector3d& v) {
      Image image(size, size, 3);
      for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(v[i % 3]);
      return image;
    };
    const MapSource map = MapOf(dir, m);
    write("rd", map.path.empty() ? constant(m.rd) : ReadImageRgb(map.path, map.shown), true);
    if (m.HasSpecular() || m.model == "specular") write("rs", constant(m.rs), true);
    if (m.model == "isotropic") write("alpha", constant(Eigen::Vector3d::Constant(m.alpha_x)), false);
    if (m.model == "anisotropic") {
      write("alpha_x", constant(Eigen::Vector3d::Constant(m.alpha_x)), false);
      write("alpha_y", constant(Eigen::Vector3d::Constant(m.alpha_y)), false);
    }
    index[scene.objects[o].name] = {{"model", m.model}, {"files", files}};
  }
  WriteFileAtomic(staged.path() / "maps.json",
                  ToJsonText({{"encoding",
                               {{"exr", "linear float"},
                                {"png", "8-bit; rd, rs sRGB-encoded (IEC 61966-2-1); alpha* linear grey"}}},
                              {"objects", index}},
                             1) +
                      "\n");
  staged.Commit();
}

}  // namespace

CommandRun AddExportCommand(CLI::App& app) {
  struct Options {
    std::string dir, format = "gltf", out, bundle;
    int map_size = 4;
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand(
      "export", "Export recovered materials (glTF 2.0, OBJ + MTL, JSON, or per-object maps)");
  command->add_option("DIR", options->dir, "A recover output folder (holding materials.json)")->required();
  command
      ->add_option("--format", options->format,
                   "gltf (with the geometry), obj (+ .mtl), json (parameters and their glTF/MTL mappings), "
                   "maps (a folder of EXR + PNG maps)")
      ->check(CLI::IsMember({"gltf", "obj", "json", "maps"}))
      ->capture_default_str();
  command
      ->add_option("--out", options->out,
                   "The file to write (.gltf, .obj with a .mtl beside it, .json), or for "
                   "maps the folder (written as a whole)")
      ->required();
  command->add_option("--bundle", options->bundle, "The bundle (default: the one materials.json names)");
  command->add_option("--map-size", options->map_size, "Edge in texels of the constant maps (--format maps)")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  AddOutputFlags(command, &options->output, "Print what was written as JSON on stdout");
  return [options] {
    const fs::path dir(options->dir);
    const std::string file = (dir / "materials.json").string();
    const nlohmann::json doc = ReadJsonFile(file, file);
    std::string bundle_path = options->bundle;
    if (bundle_path.empty()) bundle_path = JsonField(doc, file)["lumiere"]["bundle"].String();
    const Bundle bundle = LoadBundle(bundle_path);
    PrintWarnings(options->output, bundle.warnings);
    const auto materials = ReadExportMaterials(file, doc, bundle.scene);
    if (options->format == "gltf")
      WriteFileAtomic(options->out, Gltf(bundle.scene, materials, dir));
    else if (options->format == "obj")
      WriteObj(bundle.scene, materials, dir, options->out);
    else if (options->format == "json")
      WriteFileAtomic(options->out, JsonExport(materials, bundle.scene, file));
    else
      WriteMaps(bundle.scene, materials, dir, options->out, options->map_size);
    if (options->output.json) {
      nlohmann::json written = {options->out};
      if (options->format == "obj")
        written.push_back(fs::path(options->out).replace_extension(".mtl").string());
      if (options->format == "maps") written = FilesUnder(options->out);
      nlohmann::json models = nlohmann::json::object();
      for (size_t o = 0; o < bundle.scene.objects.size(); ++o)
        models[bundle.scene.objects[o].name] = materials[o].model;
      PrintJson({{"format", options->format},
                 {"out", options->out},
                 {"bundle", bundle_path},
                 {"objects", bundle.scene.objects.size()},
                 {"triangles", bundle.scene.TriangleCount()},
                 {"models", models},
                 {"written", written}});
      return 0;
    }
    if (options->output.quiet) return 0;
    std::cout << "wrote " << options->out << " (" << bundle.scene.objects.size() << " objects, "
              << bundle.scene.TriangleCount() << " triangles)\n";
    return 0;
  };
}

}  // namespace lumiere
