#include "core/io/materials_file.h"

#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/io/material_model.h"

namespace lumiere {

MaterialsForRendering ParseMaterials(const std::string& text, const std::string& file, const Scene& scene) {
  const nlohmann::json doc = ParseJson(text, file);
  const JsonField top(doc, file);
  const JsonField objects = top["objects"];
  objects.ExpectObject();
  MaterialsForRendering out;
  out.rho.assign(scene.objects.size(), Eigen::Vector3d::Zero());
  out.Ke.assign(scene.objects.size(), Eigen::Vector3d::Zero());
  auto rgb = [](const JsonField& f, bool unit) {
    const auto a = f.Numbers<3>();
    for (size_t c = 0; c < 3; ++c)
      if (a[c] < 0 || (unit && a[c] > 1)) f[c].Fail(unit ? "a reflectance in [0, 1]" : "a radiance >= 0");
    return Eigen::Vector3d(a[0], a[1], a[2]);
  };
  const std::vector<Eigen::Vector3d> known_ke = scene.KnownKe();  // where the entry gives no Ke
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const std::string& name = scene.objects[o].name;
    const auto entry = objects.Optional(name, false);
    if (!entry) objects.Error("no entry for object '" + name + "' of scene.obj (every object needs one)");
    const JsonField model_field = (*entry)["model"];
    const std::string model_name = model_field.String();
    const std::optional<MaterialModel> model = ParseModel(model_name);
    if (!model) model_field.Error("unknown model '" + model_name + "'; expected " + ModelNames());
    switch (*model) {
      case MaterialModel::kEmitter:
        if (auto ke = entry->Optional("Ke")) {
          out.Ke[o] = rgb(*ke, false);
        } else {
          out.Ke[o] = known_ke[o];
          if (out.Ke[o].isZero()) (*entry)["Ke"];  // throws: missing, and the MTL does not know it either
        }
        if (auto rd = entry->Optional("rd")) out.rho[o] = rgb(*rd, true);
        break;
      case MaterialModel::kDiffuse:
      case MaterialModel::kTextured:
      case MaterialModel::kUnobserved:
        out.rho[o] = rgb((*entry)["rd"], true);
        break;
      case MaterialModel::kSpecular:
      case MaterialModel::kDiffuseSpecular:
      case MaterialModel::kIsotropic:
      case MaterialModel::kAnisotropic:
        model_field.Error("the '" + model_name +
                          "' model is not rendered by this version of lumiere (diffuse, "
                          "textured, unobserved and emitter are)");
    }
  }
  return out;
}

}  // namespace lumiere
