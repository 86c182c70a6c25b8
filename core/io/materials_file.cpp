#include "core/io/materials_file.h"

#include "core/base/error.h"
#include "core/base/json_field.h"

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
    const std::string model = (*entry)["model"].String();
    if (model == "emitter") {
      if (auto ke = entry->Optional("Ke")) {
        out.Ke[o] = rgb(*ke, false);
      } else {
        out.Ke[o] = known_ke[o];
        if (out.Ke[o].isZero()) (*entry)["Ke"];  // throws: missing, and the MTL does not know it either
      }
      if (auto rd = entry->Optional("rd")) out.rho[o] = rgb(*rd, true);
    } else if (model == "diffuse" || model == "textured" || model == "unobserved") {
      out.rho[o] = rgb((*entry)["rd"], true);
    } else if (model == "specular" || model == "diffuse_specular" || model == "isotropic" ||
               model == "anisotropic") {
      (*entry)["model"].Error("the '" + model +
                              "' model is not rendered by this version of lumiere (diffuse, "
                              "textured, unobserved and emitter are)");
    } else {
      (*entry)["model"].Error("unknown model '" + model +
                              "'; expected diffuse, specular, diffuse_specular, "
                              "isotropic, anisotropic, textured, emitter or unobserved");
    }
  }
  return out;
}

}  // namespace lumiere
