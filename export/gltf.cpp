#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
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

// lumiere's +Z up as glTF's +Y up: -90 degrees about x, (x, y, z) ->
// (x, z, -y), as Blender's exporter turns its scenes (and
// core/io/assimp_reader.h turns back). The mesh nodes' rotation, and the
// turn of the camera node's pose.
const Eigen::Quaterniond kYUpFromZUp(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()));

// An object's triangles flat-shaded: three vertices of their own per
// triangle, with its normal (and, where needed, its tangent and texture
// coordinates), and the positions' bounds.
struct FlatMesh {
  std::vector<float> positions, normals, tangents, uvs;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
};

FlatMesh Flat(const Scene& scene, const Object& object, const GltfMapping& g, bool textured) {
  FlatMesh out;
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
    // From the vertex that comes first in its polygon: a reader that merges
    // the triangles back (core/geometry/surfaces.h) finds the polygon's
    // first corner where it was.
    int first = 0;
    auto corner = [&](int v) {
      return std::find(polygon.position.begin(), polygon.position.end(), v) - polygon.position.begin();
    };
    for (int k = 1; k < 3; ++k)
      if (corner(t.v[k]) < corner(t.v[first])) first = k;
    for (int j = 0; j < 3; ++j) {
      const int k = (first + j) % 3;
      const Eigen::Vector3f p = scene.positions[t.v[k]].cast<float>();
      out.lo = out.lo.cwiseMin(p), out.hi = out.hi.cwiseMax(p);
      out.positions.insert(out.positions.end(), {p.x(), p.y(), p.z()});
      out.normals.insert(out.normals.end(), {float(n.x()), float(n.y()), float(n.z())});
      if (g.anisotropy)
        out.tangents.insert(out.tangents.end(),
                            {float(tangent.x()), float(tangent.y()), float(tangent.z()), 1.f});
      if (corner_uv) {
        size_t c = 0;
        while (c + 1 < polygon.position.size() && polygon.position[c] != t.v[k]) ++c;
        // glTF's (0, 0) is the image's top-left, OBJ's its bottom-left.
        out.uvs.insert(out.uvs.end(), {float((*corner_uv)[c].x()), float(1 - (*corner_uv)[c].y())});
      }
    }
  }
  return out;
}

// The document being written: its binary buffer, and the arrays that refer
// to one another by index.
struct GltfDocument {
  std::string buffer;
  nlohmann::json buffer_views = nlohmann::json::array(), accessors = nlohmann::json::array();
  nlohmann::json meshes = nlohmann::json::array(), nodes = nlohmann::json::array();
  nlohmann::json materials = nlohmann::json::array(), images = nlohmann::json::array();
  nlohmann::json textures = nlohmann::json::array();
  nlohmann::json cameras = nlohmann::json::array();
  std::set<std::string> extensions_used;
  // A .glb's images are in its binary buffer, a .gltf's are data URIs.
  bool binary = false;

  // Appends `bytes` to the buffer (4-byte aligned) with a view of them;
  // returns the view's index.
  size_t AppendView(std::string_view bytes) {
    while (buffer.size() % 4) buffer.push_back('\0');
    buffer_views.push_back({{"buffer", 0}, {"byteOffset", buffer.size()}, {"byteLength", bytes.size()}});
    buffer.append(bytes);
    return buffer_views.size() - 1;
  }

  // Appends `data` with its view and accessor; returns the accessor's index.
  size_t Append(const std::vector<float>& data, int components, const char* type, int target) {
    const size_t view = AppendView({reinterpret_cast<const char*>(data.data()), data.size() * 4});
    buffer_views[view]["target"] = target;
    accessors.push_back(
        {{"bufferView", view}, {"componentType", 5126}, {"count", data.size() / components}, {"type", type}});
    return accessors.size() - 1;
  }

  // Object o's mesh and node.
  void AddMesh(size_t o, const std::string& name, const FlatMesh& mesh, bool tangents, bool textured) {
    nlohmann::json attributes;
    attributes["POSITION"] = Append(mesh.positions, 3, "VEC3", 34962);
    accessors.back()["min"] = {mesh.lo.x(), mesh.lo.y(), mesh.lo.z()};
    accessors.back()["max"] = {mesh.hi.x(), mesh.hi.y(), mesh.hi.z()};
    attributes["NORMAL"] = Append(mesh.normals, 3, "VEC3", 34962);
    if (tangents) attributes["TANGENT"] = Append(mesh.tangents, 4, "VEC4", 34962);
    if (textured) attributes["TEXCOORD_0"] = Append(mesh.uvs, 2, "VEC2", 34962);
    meshes.push_back({{"name", name}, {"primitives", {{{"attributes", attributes}, {"material", o}}}}});
    const Eigen::Quaterniond& up = kYUpFromZUp;
    nodes.push_back({{"name", name}, {"mesh", o}, {"rotation", {up.x(), up.y(), up.z(), up.w()}}});
  }

  // An object's material (its rd map, when textured, as an embedded PNG).
  void AddMaterial(const std::string& name, const ExportMaterial& m, const GltfMapping& g,
                   const MapSource& map, bool textured) {
    using nlohmann::json;
    json pbr = {{"baseColorFactor", {g.base_color.x(), g.base_color.y(), g.base_color.z(), 1.0}},
                {"metallicFactor", g.metallic},
                {"roughnessFactor", g.roughness}};
    json material = {{"name", name}, {"pbrMetallicRoughness", pbr}, {"extras", m.extras}};
    json extensions = json::object();
    if (textured) {
      // glTF's baseColorTexture is sRGB-encoded and multiplies baseColorFactor;
      // unseen texels (NaN) take the object's mean rd.
      const Image linear = ReadImageRgb(map.path, map.shown);
      const std::string png = PngBytes(SrgbRgba(linear, false, m.rd));
      if (binary)
        images.push_back(
            {{"name", name + "_rd"}, {"bufferView", AppendView(png)}, {"mimeType", "image/png"}});
      else
        images.push_back({{"name", name + "_rd"}, {"uri", "data:image/png;base64," + Base64(png)}});
      textures.push_back({{"source", images.size() - 1}});
      material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", textures.size() - 1}};
      material["pbrMetallicRoughness"]["baseColorFactor"] = {1.0, 1.0, 1.0, 1.0};
    }
    if (g.specular) {
      extensions["KHR_materials_specular"] = {
          {"specularFactor", g.specular_factor},
          {"specularColorFactor", {g.specular_color.x(), g.specular_color.y(), g.specular_color.z()}}};
      if (g.specular_factor > 0) extensions["KHR_materials_ior"] = {{"ior", g.ior}};
    }
    if (g.anisotropy)
      extensions["KHR_materials_anisotropy"] = {{"anisotropyStrength", g.anisotropy_strength},
                                                {"anisotropyRotation", 0.0}};
    if (m.Ke.maxCoeff() > 0) {
      // emissiveFactor holds at most 1: a brighter Ke is its direction times
      // KHR_materials_emissive_strength.
      const double peak = m.Ke.maxCoeff(), scale = std::max(peak, 1.0);
      material["emissiveFactor"] = {m.Ke.x() / scale, m.Ke.y() / scale, m.Ke.z() / scale};
      if (peak > 1) extensions["KHR_materials_emissive_strength"] = {{"emissiveStrength", peak}};
    }
    for (const auto& [extension, value] : extensions.items()) extensions_used.insert(extension);
    if (!extensions.empty()) material["extensions"] = extensions;
    materials.push_back(material);
  }
};

// The registered camera as a glTF camera and the node that places it. glTF's
// camera looks down its -z with +y up, OpenCV's down +z with +y down: the
// node's rotation is Q R^T diag(1, -1, -1), its translation Q C (C the camera
// centre, R = cam_from_world.R, Q kYUpFromZUp). glTF has
// neither a principal point nor distortion: the camera's extras say by how
// many pixels the principal point is off the image's centre and how far
// (pixels, at most, over the image) the distortion moves a point.
nlohmann::json CameraNode(const ExportView& view, nlohmann::json* cameras) {
  const Camera& c = view.camera;
  const Eigen::Matrix3d q = kYUpFromZUp.toRotationMatrix();
  const Eigen::Matrix3d rotation =
      q * view.cam_from_world.R.transpose() * Eigen::Vector3d(1, -1, -1).asDiagonal();
  const Eigen::Quaterniond r(rotation);
  const Eigen::Vector3d t = q * view.cam_from_world.SourceOriginInTarget();
  double distortion_px = 0;
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 8; ++j) {
      const Eigen::Vector2d pixel((c.width - 1) * i / 8.0, (c.height - 1) * j / 8.0);
      if (const auto ideal = c.UndistortPixel(pixel))
        distortion_px = std::max(distortion_px, (*ideal - pixel).norm());
    }
  const nlohmann::json intrinsics = {
      {"width", c.width},
      {"height", c.height},
      {"fx", c.fx},
      {"fy", c.fy},
      {"cx", c.cx},
      {"cy", c.cy},
      {"distortion", c.distortion},
      {"principal_point_offset_px", {c.cx - (c.width - 1) / 2.0, c.cy - (c.height - 1) / 2.0}},
      {"distortion_max_px", distortion_px}};
  cameras->push_back({{"name", "registered camera"},
                      {"type", "perspective"},
                      {"perspective",
                       {{"yfov", 2 * std::atan(c.height / (2 * c.fy))},
                        {"aspectRatio", (c.width / c.fx) / (c.height / c.fy)},
                        {"znear", kCameraNearM}}},
                      {"extras", {{"lumiere_camera", intrinsics}}}});
  return {{"name", "registered camera"},
          {"camera", cameras->size() - 1},
          {"rotation", {r.x(), r.y(), r.z(), r.w()}},
          {"translation", {t.x(), t.y(), t.z()}}};
}

// The document, its buffer in doc->buffer.
nlohmann::json Document(GltfDocument* doc, const Scene& scene, const std::vector<ExportMaterial>& materials,
                        const fs::path& dir, const std::optional<ExportView>& view) {
  using nlohmann::json;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    const ExportMaterial& m = materials[o];
    const GltfMapping g = MapToGltf(m);
    const MapSource map = MapOf(dir, m);
    const bool textured = !map.path.empty() && ObjectHasUv(scene, object);
    doc->AddMesh(o, object.name, Flat(scene, object, g, textured), g.anisotropy, textured);
    doc->AddMaterial(object.name, m, g, map, textured);
  }
  if (view) doc->nodes.push_back(CameraNode(*view, &doc->cameras));
  json scene_nodes = json::array();
  for (size_t i = 0; i < doc->nodes.size(); ++i) scene_nodes.push_back(i);
  json buffer = {{"byteLength", doc->buffer.size()}};
  if (!doc->binary) buffer["uri"] = "data:application/octet-stream;base64," + Base64(doc->buffer);
  json out = {{"asset", {{"version", "2.0"}, {"generator", "lumiere"}}},
              {"scene", 0},
              {"scenes", {{{"nodes", scene_nodes}}}},
              {"nodes", doc->nodes},
              {"meshes", doc->meshes},
              {"materials", doc->materials},
              {"accessors", doc->accessors},
              {"bufferViews", doc->buffer_views},
              {"buffers", {buffer}}};
  if (!doc->cameras.empty()) out["cameras"] = doc->cameras;
  if (!doc->images.empty()) {
    out["images"] = doc->images;
    out["textures"] = doc->textures;
  }
  // Optional extensions only (extensionsUsed, not extensionsRequired): a
  // viewer without them still shows the metallic-roughness material.
  if (!doc->extensions_used.empty()) out["extensionsUsed"] = doc->extensions_used;
  return out;
}

void AppendU32(std::string* out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(char((v >> (8 * i)) & 0xff));
}

}  // namespace

std::string Gltf(const Scene& scene, const std::vector<ExportMaterial>& materials, const fs::path& dir,
                 const std::optional<ExportView>& view) {
  GltfDocument doc;
  return ToJsonText(Document(&doc, scene, materials, dir, view), 1) + "\n";
}

// glTF 2.0's binary container: a 12-byte header ("glTF", version 2, total
// length), a JSON chunk padded with spaces and a BIN chunk padded with zeros
// to 4 bytes, lengths little-endian.
std::string Glb(const Scene& scene, const std::vector<ExportMaterial>& materials, const fs::path& dir,
                const std::optional<ExportView>& view) {
  GltfDocument doc;
  doc.binary = true;
  std::string json = Document(&doc, scene, materials, dir, view).dump();
  while (json.size() % 4) json.push_back(' ');
  while (doc.buffer.size() % 4) doc.buffer.push_back('\0');
  std::string out = "glTF";
  AppendU32(&out, 2);
  AppendU32(&out, uint32_t(12 + 8 + json.size() + 8 + doc.buffer.size()));
  AppendU32(&out, uint32_t(json.size()));
  AppendU32(&out, 0x4E4F534Au);  // "JSON"
  out += json;
  AppendU32(&out, uint32_t(doc.buffer.size()));
  AppendU32(&out, 0x004E4942u);  // "BIN\0"
  out += doc.buffer;
  return out;
}

}  // namespace lumiere
