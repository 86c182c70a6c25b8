// What the specular rungs of the ladder need per pixel (docs/method.md,
// "The hypothesis ladder", rungs 2-5): for each pixel of an object under
// test, the surface its mirror direction sees (a second index map: METHOD.md,
// "Seen through a mirror") and, for the glossy rungs, the emitters' light as
// stratified samples over each emitter polygon with their visibility.
//
// The model of an object's pixel, in radiance (the BRDF of the spec,
// f = rd / pi + rs f_s):
//   L = rd S + rs R                       (mirror, diffuse + mirror)
//   L = rd S + rs (D(alpha) + E(alpha))   (isotropic Ward)
// S = H / pi (H the irradiance of the radiosity solution at the pixel), R the
// radiance along the mirror direction (the radiosity solution at the
// surface hit there, or an emitter's Ke), D the Ward lobe over the
// emitters' samples, D = sum_k Ke f_s(l_k, v) cos(theta_k) d omega_k, and
// E the rest of the room reflected by the lobe (LobeRadiance; docs/ladder.md).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/render/forward.h"

namespace lumiere {

struct SpecularOptions {
  // k: k^2 points on each emitter triangle per pixel for the glossy lobe.
  // 6: within 0.25% of a 200 x 200 integral over the lamp at alpha 0.05
  // (8: 0.14%, 4: 0.57%; specular_test.cpp), the same rungs and alpha within
  // 0.2% of k = 8 on room_ladder, in 0.7 times the time (docs/ladder.md).
  int emitter_samples = 6;
  bool glossy = true;  // false: the mirror direction only (no emitter samples)
  void Check() const;
};

struct SpecularView {
  std::vector<size_t> pixels;           // image pixel indices (row-major)
  std::vector<int> object;              // each pixel's object
  std::vector<Eigen::Vector3d> view;    // unit, from the surface towards the camera (world)
  std::vector<Eigen::Vector3d> normal;  // the surface's unit normal
  // The first surface along the mirror direction of each entry (entry k of
  // a pixels.size() x 1 geometry; object -1 when it hits nothing).
  PixelGeometry reflected;
  // Glossy direct light: for entry k, samples [offset[k], offset[k + 1]):
  // the unit direction to the sample (world), its emitter slot (in
  // reflected.emitters order) and cos(theta_l) d omega with visibility.
  std::vector<int> offset;
  std::vector<Eigen::Vector3f> sample_direction;
  std::vector<int> sample_slot;
  std::vector<float> sample_weight;
};

// The view for the given pixels (each must see an object's front).
SpecularView ComputeSpecularView(const ForwardModel& forward, const std::vector<size_t>& pixels,
                                 const SpecularOptions& options);

// Appends `more`'s entries to `to` (a view of the same forward model and
// options): the view of each pixel does not depend on the others.
void AppendSpecularView(SpecularView* to, SpecularView more);

// Whether the mirror direction of pixel i sees an emitter's front: where no
// pixel of an object does, its highlight cannot show from this view.
bool MirrorSeesEmitter(const ForwardModel& forward, size_t pixel);

// R per entry for a solution (reflectances rho, emitter radiances Ke).
std::vector<Eigen::Vector3d> ReflectedRadiance(const ForwardModel& forward, const SpecularView& view,
                                               const ForwardResult& solution,
                                               const std::vector<Eigen::Vector3d>& rho,
                                               const std::vector<Eigen::Vector3d>& Ke);

// D per entry (RGB) for an isotropic or anisotropic lobe (x: the anisotropy
// direction, world; any tangent for an isotropic one).
Eigen::Vector3d GlossyDirect(const SpecularView& view, size_t k, const std::vector<Eigen::Vector3d>& Ke,
                             double ax, double ay, const Eigen::Vector3d& x);

// The room's light reflected by an isotropic Ward lobe at each entry of
// `view`, emitters left out (GlossyDirect has their light): for each
// roughness alpha of `alphas`,
//   E_k = 1 / n^2 sum_s w_s B_e(s) / pi,
// over n x n stratified lobe samples l_s about the entry's view (SampleWard,
// w = f_s cos / pdf), B_e(s) the radiosity of the element each sample ray
// hits (0 for nothing, an emitter, or a direction into the face). rs E is
// what a glossy surface adds to its pixel besides its highlight: the room it
// reflects, blurred by its lobe. Returns [alpha][j] for the view's entry
// entries[j].
std::vector<std::vector<Eigen::Vector3d>> LobeRadiance(const ForwardModel& forward, const SpecularView& view,
                                                       const std::vector<Eigen::Vector3d>& B,
                                                       const std::vector<double>& alphas, int n,
                                                       const std::vector<size_t>& entries);

// The emitters' light reflected once by planar mirrors onto the radiosity
// elements (METHOD.md, "Specular transport in radiosity": each emitter's
// mirror image is a virtual emitter seen through the mirror): for element i,
//   H_i = sum_m rs_m sum_e Ke_e sum_k A_k cos(theta_i) cos(theta_k') / r^2,
// over stratified samples k of emitter e reflected in mirror m's plane, kept
// when the segment from the element's centroid to the image crosses the
// mirror's front first and the reflected segment reaches the real sample
// unoccluded.
//
// And the rest of the room's light, which the mirrors reflect as they do the
// lamp's (METHOD.md: a specular receiver re-emits all it receives from each
// source's mirror image): a link from receiver i to every element j, for
// the light j reflects, with the form factor from i's centroid to j's image
// (closed form, point to polygon), kept when the segment from the centroid
// to the image of j's centroid crosses the mirror polygon, reaches it
// unoccluded and goes on from it to j unoccluded. A mirror in a closed room
// of uniform rho and emission then leaves the radiosity uniform, as the
// mirror-image room says (specular_test.cpp).
struct MirrorLight {
  std::vector<int> mirrors;   // object indices
  std::vector<int> emitters;  // object indices (slots)
  std::vector<float> factor;  // elements x mirrors x emitters
  // Links by receiver: [link_offset[i], link_offset[i + 1]).
  std::vector<int> link_offset, link_source, link_mirror;
  std::vector<float> link_factor;
  // Per element, for reflectances rs per mirror and Ke per object.
  std::vector<Eigen::Vector3d> Irradiance(const std::vector<Eigen::Vector3d>& rs,
                                          const std::vector<Eigen::Vector3d>& Ke) const;
  // The links for reflectances rs per mirror, for RadiositySystem::Solve.
  ReflectedLinks Links(const std::vector<Eigen::Vector3d>& rs) const;
};
MirrorLight ComputeMirrorLight(const ForwardModel& forward, const std::vector<int>& mirrors,
                               int emitter_samples = 6);

}  // namespace lumiere
