// The form-factor methods behind one interface (docs/architecture.md: interfaces
// and factories where there are real alternatives): each fills one row of
// the radiosity system's form-factor matrix, F(i, j) for the receiving
// element i and every element j.
//
//   kRayCast  point-to-polygon in closed form (form_factor.h) with Embree
//             visibility; the method and its near-pair averaging are
//             described in radiosity.h.
//   kHemicube hemicube with a Z-buffer (hemicube.h), at k^2 points of the
//             receiver (RadiosityOptions::hemicube_samples), averaged.
//   kABuffer  the same with the A-buffer (8 x 8 sub-cell coverage masks).
// The hemicube methods project every element and the occluders' extra
// surfaces (RayCaster triangles labelled beyond the scene's objects, tags'
// papers), so visibility among the elements is always resolved by the
// buffer itself, also without `occluders`.
#pragma once

#include <memory>
#include <string>

#include "core/geometry/scene.h"
#include "core/render/mesh.h"

namespace lumiere {

class RayCaster;
struct RadiosityOptions;

enum class FormFactorMethod { kRayCast, kHemicube, kABuffer };

// "raycast", "hemicube", "abuffer".
std::string MethodName(FormFactorMethod method);
// The inverse of MethodName; std::invalid_argument naming the three otherwise.
FormFactorMethod ParseFormFactorMethod(const std::string& name);

class FormFactorRows {
 public:
  virtual ~FormFactorRows() = default;
  // row[j] = F(i -> j) for every element j (row[i] = 0); thread-safe.
  virtual void Row(int i, float* row) const = 0;
};

// The method options.method names, over `mesh` (kept by reference: it must
// outlive the result); `occluders` may be null.
std::unique_ptr<FormFactorRows> MakeFormFactorRows(const Scene& scene, const Mesh& mesh,
                                                   const RadiosityOptions& options,
                                                   const RayCaster* occluders);

}  // namespace lumiere
