#include "core/render/budget.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <memory>

#include "core/base/seconds.h"
#include "core/geometry/raycaster.h"
#include "core/render/mesh.h"
#include "core/render/synthetic.h"

namespace lumiere {
namespace {

using Clock = SteadyClock;

constexpr int kPilotStride = 4;  // every 4th pixel of the view

// The form factors at `element_size` (metres), and the seconds they took.
std::unique_ptr<const RadiositySystem> BuildPilot(const Scene& scene, const RayCaster& occluders,
                                                  RadiosityOptions options, double element_size,
                                                  double* seconds) {
  options.mesh.element_size = element_size;
  const auto start = Clock::now();
  auto system = std::make_unique<const RadiositySystem>(scene, options, &occluders);
  *seconds = SecondsSince(start);
  return system;
}

// Seconds to trace the view's every kPilotStride-th pixel with k^2 shadow rays.
double TracePilot(const Scene& scene, const TagSet* tags, const RadiositySystem& system, const Camera& camera,
                  const Rigid3d& cam_from_world, int k, size_t* traced) {
  SyntheticOptions options;
  options.emitter_samples = k;
  const SurfaceTracer tracer(scene, tags, system, options);
  const size_t pixels = size_t(camera.width) * camera.height;
  const size_t count = (pixels + kPilotStride - 1) / kPilotStride;
  PixelGeometry g = tracer.Allocate(int(count), 1);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  const auto start = Clock::now();
  tbb::parallel_for(size_t(0), count, [&](size_t j) {
    const size_t i = j * kPilotStride;
    const auto ray = camera.Unproject({double(i % camera.width), double(i / camera.width)});
    if (ray) tracer.Trace(world_from_cam.t, world_from_cam.R * ray->normalized(), 0.0, &g, j);
  });
  *traced = count;
  return SecondsSince(start);
}

}  // namespace

BudgetPlan PlanBudget(const Scene& scene, const TagSet* tags, const Camera& camera,
                      const Rigid3d& cam_from_world, const RadiosityOptions& radiosity,
                      double default_element_size, double forward_seconds) {
  const auto start = Clock::now();
  BudgetPlan plan;
  const RayCaster occluders(scene);
  double t1 = 0, t2 = 0;
  const auto system = BuildPilot(scene, occluders, radiosity, default_element_size * 2.83, &t1);
  const double n1 = system->size(),
               n2 = BuildPilot(scene, occluders, radiosity, default_element_size * 2.0, &t2)->size();
  const double d = n2 * n2 - n1 * n1;
  plan.a = d > 0 ? std::max(0.0, (t2 - t1) / d) : t2 / std::max(1.0, n2 * n2);
  plan.t0 = std::max(0.0, t1 - plan.a * n1 * n1);
  size_t traced = 0;
  const double k1 = TracePilot(scene, tags, *system, camera, cam_from_world, 1, &traced);
  const double k2 = TracePilot(scene, tags, *system, camera, cam_from_world, 2, &traced);
  const double p = std::max<size_t>(1, traced);
  plan.c1 = std::max(0.0, (k2 - k1) / (3 * p));  // 4 - 1 more rays a pixel
  plan.c0 = std::max(0.0, k1 / p - plan.c1);
  const double pixels = double(camera.width) * camera.height;
  for (const BudgetSetting& s : kSettings) {
    MeshOptions mesh;
    mesh.element_size = default_element_size * s.element_factor;
    const double elements = double(CountElements(scene, mesh));
    const int k = s.emitter_samples;
    plan.setting = s;
    plan.element_size = mesh.element_size;
    plan.elements = int(elements);
    plan.predicted_forward_s = plan.t0 + plan.a * elements * elements + pixels * (plan.c0 + plan.c1 * k * k);
    if (plan.predicted_forward_s <= forward_seconds) break;
  }
  plan.fits = plan.predicted_forward_s <= forward_seconds;
  plan.pilot_s = SecondsSince(start);
  return plan;
}

}  // namespace lumiere
