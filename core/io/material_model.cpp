#include "core/io/material_model.h"

#include <array>
#include <utility>

namespace lumiere {

namespace {

constexpr std::array<std::pair<MaterialModel, std::string_view>, 8> kNames = {{
    {MaterialModel::kDiffuse, "diffuse"},
    {MaterialModel::kSpecular, "specular"},
    {MaterialModel::kDiffuseSpecular, "diffuse_specular"},
    {MaterialModel::kIsotropic, "isotropic"},
    {MaterialModel::kAnisotropic, "anisotropic"},
    {MaterialModel::kTextured, "textured"},
    {MaterialModel::kEmitter, "emitter"},
    {MaterialModel::kUnobserved, "unobserved"},
}};

}  // namespace

std::string_view ModelName(MaterialModel model) {
  for (const auto& [m, name] : kNames)
    if (m == model) return name;
  return "unknown";  // not reached: every enumerator is in kNames
}

std::optional<MaterialModel> ParseModel(std::string_view name) {
  for (const auto& [m, n] : kNames)
    if (n == name) return m;
  return std::nullopt;
}

std::string ModelNames() {
  std::string out;
  for (size_t i = 0; i < kNames.size(); ++i)
    out += std::string(i == 0 ? "" : i + 1 == kNames.size() ? " or " : ", ") + std::string(kNames[i].second);
  return out;
}

bool HasSpecularTerm(MaterialModel model) {
  return model == MaterialModel::kSpecular || model == MaterialModel::kDiffuseSpecular || IsWard(model);
}

bool IsWard(MaterialModel model) {
  return model == MaterialModel::kIsotropic || model == MaterialModel::kAnisotropic;
}

}  // namespace lumiere
