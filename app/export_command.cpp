// `lumiere export DIR --format gltf|obj --out FILE`: the recovered materials
// on the bundle's geometry, for renderers, engines and AR.
//
// glTF 2.0 (one self-contained .gltf, buffers as data URIs): one mesh and one
// material per object; baseColorFactor = rd (both linear), metallic 0,
// roughness 1 (a diffuse surface); emitters emissiveFactor = Ke / max(Ke) with
// KHR_materials_emissive_strength = max(Ke); lumiere's model, error and
// reliability in the material's extras.
// OBJ + MTL: Kd = rd, Ke for emitters, Ks 0 (this version recovers diffuse
// surfaces only).
#include <cmath>
#include <fstream>
#include <sstream>
#include <iostream>

#include "app/commands.h"
#include "core/bundle.h"
#include "core/json_field.h"
#include "core/base64.h"
#include "core/text_file.h"

namespace lumiere {
namespace {

struct ExportMaterial {
  std::string model;
  Eigen::Vector3d rd = Eigen::Vector3d::Constant(0.5);
  Eigen::Vector3d Ke = Eigen::Vector3d::Zero();
  nlohmann::json extras;
};

std::vector<ExportMaterial> ReadExportMaterials(const std::string& file, const nlohmann::json& doc, const Scene& scene) {
  const JsonField objects = JsonField(doc, file)["objects"];
  std::vector<ExportMaterial> out;
  for (const Object& o : scene.objects) {
    const auto entry = objects.Optional(o.name, false);
    if (!entry) objects.Error("no entry for object '" + o.name + "' of scene.obj");
    ExportMaterial m;
    m.model = (*entry)["model"].String();
    if (auto rd = entry->Optional("rd")) {
      const auto a = rd->Numbers<3>();
      m.rd = {a[0], a[1], a[2]};
    }
    if (auto ke = entry->Optional("Ke")) {
      const auto a = ke->Numbers<3>();
      m.Ke = {a[0], a[1], a[2]};
    }
    m.extras = {{"lumiere_model", m.model}};
    for (const char* key : {"error", "reliable", "why", "pixels"})
      if (entry->value().contains(key)) m.extras[key] = entry->value()[key];
    out.push_back(m);
  }
  return out;
}

std::string Gltf(const Scene& scene, const std::vector<ExportMaterial>& materials) {
  using nlohmann::json;
  std::string buffer;
  json buffer_views = json::array(), accessors = json::array(), meshes = json::array(), nodes = json::array();
  json gltf_materials = json::array();
  auto append = [&](const void* data, size_t bytes) {
    while (buffer.size() % 4) buffer.push_back('\0');
    const size_t offset = buffer.size();
    buffer.append(static_cast<const char*>(data), bytes);
    return offset;
  };
  bool emissive_strength = false;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    // Flat shading: three vertices of its own per triangle, with its normal.
    std::vector<float> positions, normals;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
    for (const Triangle& t : object.triangles) {
      const Eigen::Vector3d n = (scene.positions[t.v[1]] - scene.positions[t.v[0]])
                                    .cross(scene.positions[t.v[2]] - scene.positions[t.v[0]]).normalized();
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3f p = scene.positions[t.v[k]].cast<float>();
        lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
        positions.insert(positions.end(), {p.x(), p.y(), p.z()});
        normals.insert(normals.end(), {float(n.x()), float(n.y()), float(n.z())});
      }
    }
    const size_t count = positions.size() / 3;
    const size_t p_offset = append(positions.data(), positions.size() * 4);
    buffer_views.push_back({{"buffer", 0}, {"byteOffset", p_offset}, {"byteLength", positions.size() * 4}, {"target", 34962}});
    accessors.push_back({{"bufferView", buffer_views.size() - 1}, {"componentType", 5126}, {"count", count},
                         {"type", "VEC3"}, {"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}});
    const size_t n_offset = append(normals.data(), normals.size() * 4);
    buffer_views.push_back({{"buffer", 0}, {"byteOffset", n_offset}, {"byteLength", normals.size() * 4}, {"target", 34962}});
    accessors.push_back({{"bufferView", buffer_views.size() - 1}, {"componentType", 5126}, {"count", count}, {"type", "VEC3"}});
    meshes.push_back({{"name", object.name},
                      {"primitives", {{{"attributes", {{"POSITION", accessors.size() - 2}, {"NORMAL", accessors.size() - 1}}},
                                       {"material", o}}}}});
    nodes.push_back({{"name", object.name}, {"mesh", o}});
    const ExportMaterial& m = materials[o];
    json material = {{"name", object.name},
                     {"pbrMetallicRoughness",
                      {{"baseColorFactor", {m.rd.x(), m.rd.y(), m.rd.z(), 1.0}}, {"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}},
                     {"extras", m.extras}};
    if (m.Ke.maxCoeff() > 0) {
      const double peak = m.Ke.maxCoeff();
      material["emissiveFactor"] = {m.Ke.x() / peak, m.Ke.y() / peak, m.Ke.z() / peak};
      if (peak > 1) {
        material["extensions"] = {{"KHR_materials_emissive_strength", {{"emissiveStrength", peak}}}};
        emissive_strength = true;
      }
    }
    gltf_materials.push_back(material);
  }
  json scene_nodes = json::array();
  for (size_t i = 0; i < nodes.size(); ++i) scene_nodes.push_back(i);
  json out = {{"asset", {{"version", "2.0"}, {"generator", "lumiere"}}},
              {"scene", 0},
              {"scenes", {{{"nodes", scene_nodes}}}},
              {"nodes", nodes},
              {"meshes", meshes},
              {"materials", gltf_materials},
              {"accessors", accessors},
              {"bufferViews", buffer_views},
              {"buffers", {{{"byteLength", buffer.size()},
                            {"uri", "data:application/octet-stream;base64," + Base64(buffer)}}}}};
  if (emissive_strength) out["extensionsUsed"] = {"KHR_materials_emissive_strength"};
  return ToJsonText(out, 1) + "\n";
}

void WriteObj(const Scene& scene, const std::vector<ExportMaterial>& materials, const std::filesystem::path& path) {
  const std::filesystem::path mtl = std::filesystem::path(path).replace_extension(".mtl");
  std::ostringstream obj, m;
  obj << "# lumiere export: the recovered materials on the bundle's geometry\nmtllib " << mtl.filename().string() << "\n";
  m << "# lumiere export: Kd = rd (linear), Ke for emitters\n";
  for (const auto& p : scene.positions) obj << "v " << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    obj << "o " << object.name << "\nusemtl " << object.name << "_lumiere\n";
    for (const Polygon& p : object.polygons) {
      obj << "f";
      for (int i : p.position) obj << " " << i + 1;
      obj << "\n";
    }
    const ExportMaterial& mat = materials[o];
    m << "newmtl " << object.name << "_lumiere\n# model " << mat.model << "\nKd " << mat.rd.x() << " " << mat.rd.y() << " "
      << mat.rd.z() << "\nKs 0 0 0\n";
    if (mat.Ke.maxCoeff() > 0) m << "Ke " << mat.Ke.x() << " " << mat.Ke.y() << " " << mat.Ke.z() << "\n";
  }
  WriteFileAtomic(mtl, m.str());
  WriteFileAtomic(path, obj.str());
}

}  // namespace

CommandRun AddExportCommand(CLI::App& app) {
  struct Options {
    std::string dir, format = "gltf", out, bundle;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("export", "Export recovered materials with the geometry (glTF 2.0, OBJ + MTL)");
  command->add_option("DIR", options->dir, "A recover output folder (holding materials.json)")->required();
  command->add_option("--format", options->format, "gltf or obj")
      ->check(CLI::IsMember({"gltf", "obj"}))
      ->capture_default_str();
  command->add_option("--out", options->out, "The file to write (.gltf, or .obj with a .mtl beside it)")->required();
  command->add_option("--bundle", options->bundle, "The bundle (default: the one materials.json names)");
  return [options] {
    const std::string file = (std::filesystem::path(options->dir) / "materials.json").string();
    const nlohmann::json doc = ReadJsonFile(file, file);
    std::string bundle_path = options->bundle;
    if (bundle_path.empty()) bundle_path = JsonField(doc, file)["lumiere"]["bundle"].String();
    const Bundle bundle = LoadBundle(bundle_path);
    const auto materials = ReadExportMaterials(file, doc, bundle.scene);
    if (options->format == "gltf") WriteFileAtomic(options->out, Gltf(bundle.scene, materials));
    else WriteObj(bundle.scene, materials, options->out);
    std::cout << "wrote " << options->out << " (" << bundle.scene.objects.size() << " objects, "
              << bundle.scene.TriangleCount() << " triangles)\n";
    return 0;
  };
}

}  // namespace lumiere
