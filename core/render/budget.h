// `lumiere recover --budget SECONDS`: a point on the speed /
// accuracy curve chosen for a time budget.
//
// The forward model's one-off cost (form factors and the view's pixel
// geometry) is predicted from a pilot on this scene and this machine:
//   t = t0 + a N^2 + P (c0 + c1 k^2)
// for N elements, P pixels and k^2 shadow rays per pixel and emitter
// polygon; t0 and a from the form factors of two meshes 2 and 2.83 times
// coarser than the default (a sixteenth and a sixty-fourth of its pairs),
// c0 and c1 from every 4th pixel traced with k = 1 and k = 2. The plan is
// the first setting of kSettings (finest first) whose prediction fits the
// forward share of the budget; recovery then runs against a deadline (fewer
// diffuse passes and ladder rounds: core/inverse/inverse.h, core/inverse/ladder.h).
// docs/budget.md gives the measured curve.
#pragma once

#include <string>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/bundle.h"
#include "core/render/radiosity.h"

namespace lumiere {

// The settings a budget chooses from, finest first: element size as a
// multiple of the default, k (shadow rays k^2 per emitter polygon), the
// glossy lobe's samples (k_g^2 per emitter triangle), the most diffuse
// passes a round and the most pixels a rung is fitted on (0: all). The
// first is recover's default.
struct BudgetSetting {
  double element_factor;
  int emitter_samples;
  int glossy_samples;
  int max_iterations;
  size_t climb_pixels;
};
inline constexpr BudgetSetting kSettings[] = {{1.0, 4, 6, 20, 0},      {1.0, 3, 6, 16, 20000},
                                              {1.41, 3, 6, 12, 10000}, {1.41, 2, 4, 10, 6000},
                                              {2.0, 2, 4, 8, 4000},    {2.0, 1, 2, 6, 2000}};
// (Coarser than twice the default, 0.5 m in a 4 m room, the forward model's
// own error on large walls passes the ladder's thresholds: room_diffuse's
// ceiling came out diffuse_specular at 2.83 and 4 times.)

struct BudgetPlan {
  BudgetSetting setting = kSettings[0];
  double element_size = 0;               // metres
  int elements = 0;                      // of that mesh
  double predicted_forward_s = 0;        // form factors and pixel geometry
  bool fits = true;                      // false: even the coarsest is predicted over the forward share
  double t0 = 0, a = 0, c0 = 0, c1 = 0;  // the pilot's cost model (seconds)
  double pilot_s = 0;                    // what the pilot took
};

// `forward_seconds`: the forward model's share of the budget.
// `default_element_size`: recover's element size without a budget.
BudgetPlan PlanBudget(const Scene& scene, const TagSet* tags, const Camera& camera,
                      const Rigid3d& cam_from_world, const RadiosityOptions& radiosity,
                      double default_element_size, double forward_seconds);

}  // namespace lumiere
