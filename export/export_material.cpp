#include "export/export_material.h"

#include <algorithm>
#include <cmath>

#include "core/base/json_field.h"
#include "core/io/bundle_paths.h"

namespace lumiere {
namespace {

Eigen::Vector3d Reflectance(const JsonField& field) {
  const auto a = field.Numbers<3>();
  for (size_t i = 0; i < 3; ++i)
    if (a[i] < 0 || a[i] > 1) field[i].Fail("a reflectance in [0, 1]");
  return {a[0], a[1], a[2]};
}

double Roughness(const JsonField& field) {
  const double alpha = field.Number();
  if (!(alpha > 0 && alpha <= 1)) field.Fail("a Ward roughness (RMS slope) in (0, 1]");
  return alpha;
}

}  // namespace

std::vector<ExportMaterial> ReadExportMaterials(const std::string& file, const nlohmann::json& doc,
                                                const Scene& scene) {
  const JsonField objects = JsonField(doc, file)["objects"];
  objects.ExpectObject();
  std::vector<ExportMaterial> out;
  for (const Object& o : scene.objects) {
    const auto entry = objects.Optional(o.name, false);
    if (!entry) objects.Error("no entry for object '" + o.name + "' of scene.obj");
    entry->ExpectObject();
    ExportMaterial m;
    const JsonField model_field = (*entry)["model"];
    const std::string name = model_field.String();
    const std::optional<MaterialModel> parsed = ParseModel(name);
    if (!parsed) model_field.Fail("one of " + ModelNames());
    m.model = *parsed;
    const MaterialModel model = m.model;
    const bool mirror = model == MaterialModel::kSpecular;
    // rd: required where the model has a diffuse term (a mirror's is 0).
    if (model != MaterialModel::kEmitter && model != MaterialModel::kUnobserved && !mirror)
      m.rd = Reflectance((*entry)["rd"]);
    else if (auto rd = entry->Optional("rd"); rd && !mirror)
      m.rd = Reflectance(*rd);  // an emitter's or unobserved object's, when given
    else if (!mirror)
      m.rd = Eigen::Vector3d::Constant(-1);  // unknown: mid grey, below
    if (HasSpecularTerm(model)) m.rs = Reflectance((*entry)["rs"]);
    if (model == MaterialModel::kIsotropic) m.alpha_x = m.alpha_y = Roughness((*entry)["alpha"]);
    if (model == MaterialModel::kAnisotropic) {
      m.alpha_x = Roughness((*entry)["alpha_x"]);
      m.alpha_y = Roughness((*entry)["alpha_y"]);
      const JsonField d = (*entry)["direction"];
      const auto a = d.Numbers<3>();
      const Eigen::Vector3d x(a[0], a[1], a[2]);
      if (std::abs(x.norm() - 1) > 1e-3) d.Fail("a unit vector");
      m.direction = x.normalized();
    }
    if (auto map = entry->Optional("map")) {
      m.map = map->String();
      // A map is read (and embedded, or copied) from the recover folder only.
      const auto path = ResolveInside(std::filesystem::path(file).parent_path(), m.map);
      if (!path) map->Fail("a path inside the folder of materials.json (relative, not leaving it)");
      std::error_code ec;
      if (!std::filesystem::is_regular_file(*path, ec))
        map->Error("the map '" + m.map + "' is not in the folder of materials.json (" +
                   (std::filesystem::exists(*path, ec) ? "not a regular file" : "not found") + ")");
    }
    if (model == MaterialModel::kTextured && m.map.empty()) (*entry)["map"].Fail("the path of the rd map");
    if (model != MaterialModel::kTextured) m.map.clear();  // only the textured rung has an rd map
    if (model == MaterialModel::kEmitter) {
      const JsonField ke = (*entry)["Ke"];
      const auto a = ke.Numbers<3>();
      for (size_t i = 0; i < 3; ++i)
        if (a[i] < 0) ke[i].Fail("a radiance >= 0");
      m.Ke = {a[0], a[1], a[2]};
    }
    m.extras = {{"lumiere_model", name}};
    for (const char* key : {"error", "reliable", "why", "pixels"})
      if (entry->value().contains(key)) m.extras[key] = entry->value()[key];
    if (m.rd.x() < 0) {
      m.rd = Eigen::Vector3d::Constant(0.5);
      m.extras["note"] = "no rd: exported as mid grey";
    }
    out.push_back(m);
  }
  return out;
}

// The mappings (docs/export.md says the same, with what each loses):
// - diffuse, textured, unobserved: baseColor = rd (both linear), metallic 0,
//   roughness kLambertianRoughness, and KHR_materials_specular with factor 0 and colour 0: a
//   Lambertian surface has no specular layer (F0 0; Blender's Specular 0).
// - specular (a mirror, rd 0): a metal, baseColor = rs (the metal's F0),
//   roughness 0.
// - diffuse_specular, isotropic, anisotropic: a dielectric, baseColor = rd,
//   with KHR_materials_ior and KHR_materials_specular setting its F0 to rs:
//     F0 = min(((ior - 1) / (ior + 1))^2 specularColorFactor, 1) specularFactor,
//     F90 = specularFactor,
//   so ior = IorOfF0(max(rs)), specularFactor 1 and specularColorFactor =
//   rs / F0OfIor(ior) (rs / max(rs), 1 in its largest channel) give F0 = rs
//   exactly, and F90 = 1 (Schlick's curve from rs at normal incidence to 1 at
//   grazing, a dielectric's Fresnel). Blender 3.4's importer reads this as
//   intended: it ignores specularFactor and sets Specular =
//   luminance(specularColorFactor) F0OfIor(ior) / 0.08, i.e. its F0 (0.08
//   Specular) is the luminance of rs. (An F0 carried by a large
//   specularColorFactor at ior 1.5, as the extension also allows, reads in
//   Blender as F0 ~ 1, a near mirror.)
//   Roughness: glTF's GGX alpha = roughness^2 (glTF 2.0 spec, appendix B),
//   and GgxRoughness gives the GGX alpha closest to the Ward lobe's
//   (0.925 alpha; Walter et al. 2007, section 5.2, match them at equal
//   alpha to first order); 0 for diffuse_specular's mirror lobe.
// - anisotropic: KHR_materials_anisotropy has alpha_t = mix(r^2, 1, s^2)
//   along the tangent and alpha_b = r^2 across it. With a and A the GGX
//   alphas of min(alpha_x, alpha_y) and max(alpha_x, alpha_y):
//     roughness = sqrt(a), s = sqrt((A - a) / (1 - a)),
//   and the tangent (TANGENT, anisotropyRotation 0) along the rougher axis.
GltfMapping MapToGltf(const ExportMaterial& m) {
  GltfMapping g;
  g.base_color = m.rd;
  if (m.model == MaterialModel::kSpecular) {
    g.base_color = m.rs;
    g.metallic = 1;
    g.roughness = 0;
    return g;
  }
  g.specular = true;
  g.ior = IorOfF0(m.rs.maxCoeff());
  if (!m.HasSpecular() || !(F0OfIor(g.ior) > 0)) {
    // Lambertian (or an rs so small that its ior rounds to 1): no specular
    // layer at all (glTF's dielectric would keep F0 0.04, and Blender's
    // importer Specular 0.5, without it).
    g.ior = 1.5;
    g.specular_factor = 0;
    g.specular_color = Eigen::Vector3d::Zero();
    return g;
  }
  g.specular_factor = 1;
  g.specular_color = m.rs / F0OfIor(g.ior);
  const double a = kGgxAlphaPerWard * std::min(m.alpha_x, m.alpha_y);
  const double big = kGgxAlphaPerWard * std::max(m.alpha_x, m.alpha_y);
  g.roughness = std::sqrt(a);
  if (m.IsAnisotropic()) {
    g.anisotropy = true;
    g.anisotropy_strength = a < 1 ? std::sqrt((big - a) / (1 - a)) : 0;
    g.direction = *m.direction;
    g.rougher_along_direction = m.alpha_x >= m.alpha_y;
  }
  return g;
}

// A diffuse surface: Kd = rd, Ka 0, no Ks (Blender: Specular 0), Ns for
// kLambertianRoughness, illum 1. A mirror: a metal, Kd = Ks = rs, Ka 1 (Blender's
// Metallic 1), Ns 1000 (roughness 0), illum 3. A dielectric with a lobe
// (diffuse_specular, isotropic, anisotropic): Kd = rd, Ka 0, Ks = rs / 0.08
// (Blender's Specular for F0 = rs; grey in Blender: the mean), Ns from the
// roughness glTF gets (NsOfRoughness), illum 2 (illum 3 would make it a metal
// in Blender). Anisotropy has no MTL form: alpha = sqrt(alpha_x alpha_y), the
// lobe's solid-angle width (Ward 1992).
MtlMapping MapToMtl(const ExportMaterial& m) {
  MtlMapping t;
  t.kd = m.rd;
  if (m.model == MaterialModel::kSpecular) {
    t.kd = t.ks = m.rs;
    t.ka = Eigen::Vector3d::Ones();
    t.ns = 1000;
    t.roughness = 0;
    t.metallic = 1;
    t.illum = 3;
    return t;
  }
  if (!m.HasSpecular()) return t;
  t.ks = m.rs / kBlenderSpecularF0;
  t.roughness = GgxRoughness(std::sqrt(m.alpha_x * m.alpha_y));
  t.ns = NsOfRoughness(t.roughness);
  t.illum = 2;
  return t;
}

double GgxRoughness(double alpha) { return std::sqrt(kGgxAlphaPerWard * alpha); }

double NsOfRoughness(double roughness) { return 1000 * std::pow(1 - std::clamp(roughness, 0.0, 1.0), 2); }

double IorOfF0(double f0) {
  const double r = std::sqrt(std::clamp(f0, 0.0, kMaxIorF0));
  return (1 + r) / (1 - r);
}

double F0OfIor(double ior) { return std::pow((ior - 1) / (ior + 1), 2); }

nlohmann::json MaterialJson(const ExportMaterial& m) {
  using nlohmann::json;
  auto vec = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  const MaterialModel model = m.model;
  const bool emitter = model == MaterialModel::kEmitter;
  json j = {{"model", ModelName(model)}};
  if (!emitter) j["rd"] = vec(m.rd);
  if (model == MaterialModel::kSpecular || m.HasSpecular()) j["rs"] = vec(m.rs);
  if (model == MaterialModel::kIsotropic) j["alpha"] = m.alpha_x;
  if (model == MaterialModel::kAnisotropic) {
    j["alpha_x"] = m.alpha_x;
    j["alpha_y"] = m.alpha_y;
    j["direction"] = vec(*m.direction);
  }
  if (!m.map.empty()) j["map"] = m.map;
  if (emitter) j["Ke"] = vec(m.Ke);
  const GltfMapping g = MapToGltf(m);
  json gltf = {{"baseColorFactor", vec(g.base_color)},
               {"metallicFactor", g.metallic},
               {"roughnessFactor", g.roughness}};
  if (g.specular) {
    gltf["KHR_materials_specular"] = {{"specularFactor", g.specular_factor},
                                      {"specularColorFactor", vec(g.specular_color)}};
    if (g.specular_factor > 0) gltf["KHR_materials_ior"] = {{"ior", g.ior}};
  }
  if (g.anisotropy)
    gltf["KHR_materials_anisotropy"] = {
        {"anisotropyStrength", g.anisotropy_strength},
        {"anisotropyRotation", 0.0},
        {"tangent", g.rougher_along_direction ? "direction" : "normal x direction"}};
  if (emitter) gltf["emissive"] = vec(m.Ke);
  j["gltf"] = gltf;
  const MtlMapping t = MapToMtl(m);
  j["mtl"] = {
      {"Kd", vec(t.kd)}, {"Ka", vec(t.ka)}, {"Pr", t.roughness}, {"Pm", t.metallic}, {"illum", t.illum}};
  if (t.ks.maxCoeff() > 0) j["mtl"]["Ks"] = vec(t.ks);
  if (t.ns >= 0) j["mtl"]["Ns"] = t.ns;
  if (emitter) j["mtl"]["Ke"] = vec(m.Ke);
  for (const auto& [key, value] : m.extras.items())
    if (key != "lumiere_model") j[key] = value;
  return j;
}

}  // namespace lumiere
