// materials.json as the input of `lumiere render` (docs/bundle_format.md,
// "Material output"): one entry per object of scene.obj; fields a model does
// not use are ignored; a missing object is an error.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geometry/scene.h"

namespace lumiere {

struct MaterialsForRendering {
  std::vector<Eigen::Vector3d> rho;  // per object
  std::vector<Eigen::Vector3d> Ke;   // per object (0 unless it emits)
};

// Reads `text` (file `file`) for `scene`. Models the forward renderer can
// draw: diffuse, textured (its mean rd), unobserved (with an rd), emitter.
// The others (specular, diffuse_specular, isotropic, anisotropic) are an
// InputError saying so. Ke of an emitter: the file's, else the MTL's.
MaterialsForRendering ParseMaterials(const std::string& text, const std::string& file, const Scene& scene);

}  // namespace lumiere
