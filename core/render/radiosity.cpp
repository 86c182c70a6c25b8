#include "core/render/radiosity.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/render/form_factor_rows.h"

namespace lumiere {

void RadiosityOptions::Check() const {
  mesh.Check();
  if (near_samples < 1 || near_samples > 32) throw std::invalid_argument("near samples must be 1 to 32");
  if (emitter_pair_samples < 0 || emitter_pair_samples > 32)
    throw std::invalid_argument("emitter pair samples must be 0 to 32, got " +
                                std::to_string(emitter_pair_samples));
  if (visibility_samples < 1 || visibility_samples > 16)
    throw std::invalid_argument("visibility samples must be 1 to 16");
  if (!(near_factor >= 0)) throw std::invalid_argument("near factor must be >= 0");
  if (!(far_factor == 0 || far_factor >= 1))
    throw std::invalid_argument("far-pair factor must be 0 (off) or >= 1, got " + std::to_string(far_factor));
  if (!(single_ray_below >= 0 && single_ray_below <= 1))
    throw std::invalid_argument("single-ray form-factor threshold must be 0 to 1, got " +
                                std::to_string(single_ray_below));
  if (!(tolerance > 0)) throw std::invalid_argument("tolerance must be positive");
  if (!(max_memory_gib > 0) || !std::isfinite(max_memory_gib))
    throw std::invalid_argument("the memory limit must be a positive number of GiB");
  if (max_iterations < 1) throw std::invalid_argument("max iterations must be >= 1");
  if (hemicube_cells < 2 || hemicube_cells > 4096 || hemicube_cells % 2)
    throw std::invalid_argument("hemicube cells must be even, 2 to 4096, got " +
                                std::to_string(hemicube_cells));
  if (hemicube_samples < 1 || hemicube_samples > 16)
    throw std::invalid_argument("hemicube samples must be 1 to 16, got " + std::to_string(hemicube_samples));
}

size_t RadiosityOptions::MaxElements() const {
  return size_t(std::sqrt(max_memory_gib * double(1ull << 30) / sizeof(float)));
}

namespace {

MeshOptions LimitedMesh(const RadiosityOptions& options) {
  options.Check();
  MeshOptions mesh = options.mesh;
  mesh.max_elements = options.MaxElements();
  mesh.max_elements_why =
      "their form factors would take more than " + Significant(options.max_memory_gib, 3) + " GiB";
  return mesh;
}

}  // namespace

RadiositySystem::RadiositySystem(const Scene& scene, const RadiosityOptions& options,
                                 const RayCaster* occluders, const Progress& progress)
    : mesh_(BuildMesh(scene, LimitedMesh(options))) {
  const int n = size();
  f_.assign(size_t(n) * n, 0.0f);
  const std::unique_ptr<FormFactorRows> rows = MakeFormFactorRows(scene, mesh_, options, occluders);
  std::atomic<int> done{0};
  std::atomic<bool> cancelled{false};
  tbb::parallel_for(0, n, [&](int i) {
    if (cancelled) return;
    rows->Row(i, &f_[size_t(i) * n]);
    const int finished = ++done;
    if (progress && (finished % 64 == 0 || finished == n) && !progress(double(finished) / n))
      cancelled = true;
  });
  if (cancelled) throw Cancelled();
}

std::vector<Eigen::Vector3d> RadiositySystem::Emission(const Scene& scene,
                                                       const std::vector<Eigen::Vector3d>* Ke) const {
  std::vector<Eigen::Vector3d> E(size(), Eigen::Vector3d::Zero());
  for (int i = 0; i < size(); ++i) {
    const Element& e = mesh_.elements[i];
    const Polygon& polygon = scene.objects[e.object].polygons[e.polygon];
    if (!scene.PolygonEmits(polygon)) continue;
    const Eigen::Vector3d radiance = Ke ? (*Ke)[e.object] : scene.MaterialOf(polygon)->Ke;
    E[i] = M_PI * radiance;
  }
  return E;
}

RadiositySolution RadiositySystem::Solve(const Scene& scene, const std::vector<Eigen::Vector3d>& rho,
                                         const std::vector<Eigen::Vector3d>* Ke,
                                         const std::vector<Eigen::Vector3d>* extra,
                                         const ReflectedLinks* links) const {
  const int n = size();
  std::vector<Eigen::Vector3d> E = Emission(scene, Ke);
  const std::vector<Eigen::Vector3d> emission = links ? E : std::vector<Eigen::Vector3d>();
  if (extra)
    for (int i = 0; i < n; ++i) E[i] += rho[mesh_.elements[i].object].cwiseProduct((*extra)[i]);
  RadiositySolution s;
  s.B = E;
  s.H.assign(n, Eigen::Vector3d::Zero());
  for (s.iterations = 1; s.iterations <= 10000; ++s.iterations) {
    double change = 0, largest = 1e-300;
    for (int i = 0; i < n; ++i) {
      const float* row = &f_[size_t(i) * n];
      Eigen::Vector3d h = Eigen::Vector3d::Zero();
      for (int j = 0; j < n; ++j) h += double(row[j]) * s.B[j];
      if (links) h += links->Gather(i, s.B, emission);
      const Eigen::Vector3d b = E[i] + rho[mesh_.elements[i].object].cwiseProduct(h);
      change = std::max(change, (b - s.B[i]).cwiseAbs().maxCoeff());
      largest = std::max(largest, b.maxCoeff());
      s.B[i] = b;
      s.H[i] = h;
    }
    s.residual = change / largest;
    if (s.residual <= 1e-7) break;
  }
  // Irradiance consistent with the final B.
  for (int i = 0; i < n; ++i) {
    const float* row = &f_[size_t(i) * n];
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    for (int j = 0; j < n; ++j) h += double(row[j]) * s.B[j];
    if (links) h += links->Gather(i, s.B, emission);
    s.H[i] = h;
  }
  return s;
}

RadiositySolution RadiositySystem::Shoot(const Scene& scene, const std::vector<Eigen::Vector3d>& rho,
                                         double energy_threshold, int max_shots) const {
  const int n = size();
  const std::vector<Eigen::Vector3d> E = Emission(scene, nullptr);
  RadiositySolution s;
  s.B = E;
  std::vector<Eigen::Vector3d> unshot = E;
  // Power per channel; the largest channel decides (so no channel is left unshot).
  auto luminance = [](const Eigen::Vector3d& c) { return c.maxCoeff(); };
  double emitted = 0;
  for (int i = 0; i < n; ++i) emitted += luminance(E[i]) * mesh_.elements[i].area;
  for (s.iterations = 0; s.iterations < max_shots; ++s.iterations) {
    int best = -1;
    double best_power = 0;
    for (int i = 0; i < n; ++i) {
      const double power = luminance(unshot[i]) * mesh_.elements[i].area;
      if (power > best_power) best_power = power, best = i;
    }
    s.residual = emitted > 0 ? best_power / emitted : 0;
    if (best < 0 || s.residual <= energy_threshold) break;
    const Eigen::Vector3d shot = unshot[best];
    unshot[best].setZero();
    // Element j receives rho_j F_j,best dB_best.
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector3d delta = rho[mesh_.elements[j].object].cwiseProduct(double(F(j, best)) * shot);
      s.B[j] += delta;
      unshot[j] += delta;
    }
  }
  s.H.assign(n, Eigen::Vector3d::Zero());
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) s.H[i] += double(F(i, j)) * s.B[j];
  return s;
}

}  // namespace lumiere
