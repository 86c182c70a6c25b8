// Diffuse global illumination by radiosity (docs/method.md, "Forward
// rendering"): B_i = E_i + rho_i sum_j F_ij B_j over the mesh's elements.
//
// RadiositySystem holds everything that depends on geometry alone (the mesh
// and the form-factor matrix with its visibility), computed once; a solve
// for new reflectances or emissions reuses it and costs milliseconds, which
// is what the inverse loop needs.
//
// Form factors: ray casting, point-to-polygon in closed form (form_factor.h)
// from the receiver's centroid, or averaged over k^2 stratified receiver
// points for near pairs (centroids closer than near_factor x the sum of the
// elements' sizes), times the visibility fraction of v^2 Embree rays, each
// from one of v^2 stratified points on the receiver to one on the emitter
// (so a receiver partly covered by another surface, as a ceiling above a
// flush light, sees in part). Pairs whose emitter element emits
// light are always averaged over the receiver points, visibility included
// (direct light varies most across a receiver).
//
// Or by hemicube, with a Z-buffer or with the A-buffer (hemicube.h,
// form_factor_rows.h): RadiosityOptions::method chooses, ray casting by
// default; docs/form_factors.md compares them.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <vector>

#include "core/geometry/scene.h"
#include "core/render/form_factor_rows.h"
#include "core/render/mesh.h"

namespace lumiere {

class RayCaster;

struct RadiosityOptions {
  MeshOptions mesh;
  int near_samples = 4;  // k: k^2 receiver points for near pairs
  // Ray casting: k^2 receiver points (each with v^2 rays) for the pairs whose
  // source emits; 0: near_samples.
  int emitter_pair_samples = 0;
  double near_factor = 2.0;
  int visibility_samples = 2;  // v: v^2 visibility rays per element pair
  // Ray casting: pairs that are neither near nor lit by an emitter and whose
  // unoccluded form factor is under this take one visibility ray, centroid
  // to centroid, instead of v^2 (0: off). Their visibility is then 0 or 1.
  double single_ray_below = 0;
  // Ray casting: pairs that are neither near nor lit by an emitter, whose
  // centroids are farther apart than this x the larger element's size
  // (sqrt of its area) and whose source lies wholly above the receiver's
  // horizon, take the differential form factor cos_i cos_j A_j / (pi r^2)
  // from the receiver's centroid instead of the closed form (0: off, else
  // >= 1). Its error against the closed form goes as (size / r)^2, of either
  // sign: 0.33 (size / r)^2 for a square on the receiver's axis, at most
  // 0.59 (size / r)^2 over every pair of a meshed cube, so under 1% (the
  // closed-form tests' tolerance) from 8 (radiosity_test.cpp, docs/forward.md).
  double far_factor = 0;
  FormFactorMethod method = FormFactorMethod::kRayCast;
  // Hemicube methods: R, cells across the top face (R x R top, R x R/2 per
  // side; even, 2 to 4096), and k: k^2 hemicubes per receiving element,
  // stratified over it (1: at its centroid). Defaults from the closed-form
  // tests (hemicube_test.cpp, docs/form_factors.md).
  int hemicube_cells = 64;
  int hemicube_samples = 1;
  // Hemicube methods: near pairs (as above) and emitters take the closed-form
  // form factor averaged over the k^2 (near_samples) receiver points times
  // the hemicube's visibility (its value over the closed form at the same
  // points), since a hemicube gives the form factor of a point, not of an area.
  bool hemicube_near_averaging = true;
  double tolerance = 1e-7;  // Gauss-Seidel: stop when max |dB| <= tolerance x max B
  int max_iterations = 500;
  // The form factors are a dense n x n float matrix: a mesh whose matrix
  // would pass this many GiB is refused before it is built (LimitError). 4
  // GiB is 32,768 elements, some hours of form factors on two cores.
  double max_memory_gib = 4;
  // The most elements max_memory_gib allows.
  size_t MaxElements() const;
  void Check() const;
};

// Reflected light reaching element i from element j by way of a specular
// reflector (a planar mirror: core/inverse/specular.h MirrorLight): the form factor
// from i to j's mirror image, seen through the mirror, times the mirror's rs,
// applied to j's reflected radiosity B_j - E_j (what emitters emit reaches
// the elements through mirrors as MirrorLight's sampled direct light).
// Sparse, by receiver: links offset[i] to offset[i + 1].
struct ReflectedLinks {
  std::vector<int> offset;  // elements + 1 (empty: no links)
  std::vector<int> source;
  std::vector<Eigen::Vector3f> weight;
  // sum over i's links of weight x (B - emission)[source].
  Eigen::Vector3d Gather(int i, const std::vector<Eigen::Vector3d>& B,
                         const std::vector<Eigen::Vector3d>& emission) const {
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    if (offset.empty()) return h;
    for (int k = offset[i]; k < offset[i + 1]; ++k)
      h += weight[k].cast<double>().cwiseProduct(B[source[k]] - emission[source[k]]);
    return h;
  }
};

// Called with the fraction done; returning false cancels (std::runtime_error
// "cancelled").
using Progress = std::function<bool(double)>;

struct RadiositySolution {
  std::vector<Eigen::Vector3d> B;  // radiosity per element (pi x radiance)
  std::vector<Eigen::Vector3d> H;  // irradiance per element, sum_j F_ij B_j
  int iterations = 0;
  double residual = 0;  // max |dB| / max B at the last sweep
};

class RadiositySystem {
 public:
  // `occluders` may be null (no visibility: every pair sees each other).
  RadiositySystem(const Scene& scene, const RadiosityOptions& options, const RayCaster* occluders,
                  const Progress& progress = {});

  const Mesh& mesh() const { return mesh_; }
  int size() const { return int(mesh_.elements.size()); }
  // Element i receiving from element j.
  float F(int i, int j) const { return f_[size_t(i) * size() + j]; }

  // Gauss-Seidel on the whole system. `rho` per object (linear RGB); the
  // emission per element is pi x Ke of its polygon's material (`Ke` per
  // object overrides, for emitters of unknown or fitted radiance, when given).
  // `extra`: irradiance per element from outside the system (light reflected
  // by mirrors: core/inverse/specular.h MirrorLight), reflected as rho x extra.
  // `links`: radiosity reaching elements through mirrors, part of the system
  // (H_i = sum_j F_ij B_j + links.Gather(i, B, emission)).
  RadiositySolution Solve(const Scene& scene, const std::vector<Eigen::Vector3d>& rho,
                          const std::vector<Eigen::Vector3d>* Ke = nullptr,
                          const std::vector<Eigen::Vector3d>* extra = nullptr,
                          const ReflectedLinks* links = nullptr) const;

  // Progressive refinement (shooting): shoots the element of largest unshot
  // power (its largest channel x area) until the unshot power is under
  // `energy_threshold` x the emitted power or after `max_shots`.
  RadiositySolution Shoot(const Scene& scene, const std::vector<Eigen::Vector3d>& rho,
                          double energy_threshold, int max_shots) const;

  // The per-element emission (radiosity) Solve uses.
  std::vector<Eigen::Vector3d> Emission(const Scene& scene, const std::vector<Eigen::Vector3d>* Ke) const;

 private:
  Mesh mesh_;
  std::vector<float> f_;
};

}  // namespace lumiere
