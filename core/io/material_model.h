// The material models of materials.json (docs/bundle_format.md, "Material
// output"): the ladder's models in ladder order, then the two an object has
// off the ladder. ModelName and ParseModel are the one conversion between
// these and the names the files use.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace lumiere {

enum class MaterialModel {
  kDiffuse,          // rd
  kSpecular,         // a mirror: rs (and rd 0)
  kDiffuseSpecular,  // rd and a mirror term rs
  kIsotropic,        // rd, rs and an isotropic Ward lobe (alpha)
  kAnisotropic,      // rd, rs and an anisotropic Ward lobe (alpha_x, alpha_y, direction)
  kTextured,         // rd per texel (a map), its mean as rd
  kEmitter,          // a light source: Ke (and an rd where known)
  kUnobserved,       // too few usable pixels to be measured
};

// The file's name: "diffuse", "specular", "diffuse_specular", "isotropic",
// "anisotropic", "textured", "emitter", "unobserved".
std::string_view ModelName(MaterialModel model);
// The model of a file's name; nullopt for any other string.
std::optional<MaterialModel> ParseModel(std::string_view name);
// Every name, comma-separated with a final "or", for error messages.
std::string ModelNames();

// The models whose BRDF has a specular term rs: specular, diffuse_specular,
// isotropic and anisotropic.
bool HasSpecularTerm(MaterialModel model);
// The Ward models: isotropic and anisotropic.
bool IsWard(MaterialModel model);

}  // namespace lumiere
