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

}  // namespace lumiere
