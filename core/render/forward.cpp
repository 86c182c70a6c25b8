#include "core/render/forward.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <stdexcept>

#include "core/render/index_map.h"

namespace lumiere {

namespace {

// `progress` over [offset, offset + 0.5].
Progress Half(const Progress& progress, double offset) {
  if (!progress) return {};
  return [=](double f) { return progress(offset + 0.5 * f); };
}

}  // namespace

std::shared_ptr<const ForwardGeometry> BuildForwardGeometry(const Scene& scene, const TagSet* tags,
                                                            const ForwardOptions& options,
                                                            const Progress& progress) {
  options.Check();
  auto out = std::make_shared<ForwardGeometry>();
  // Radiosity visibility against the scene alone: the tag papers are too
  // small to matter to the light transport (they are a few mm proud of their wall).
  out->occluders = std::make_unique<RayCaster>(scene);
  out->system = std::make_unique<RadiositySystem>(scene, options.radiosity, out->occluders.get(), progress);
  out->tracer = std::make_unique<SurfaceTracer>(scene, tags, *out->system, options.synthetic);
  return out;
}

ForwardModel::ForwardModel(const Scene& scene, const TagSet* tags, const Camera& camera,
                           const Rigid3d& cam_from_world, const ForwardOptions& options,
                           const Progress& progress)
    : ForwardModel(scene, tags, camera, cam_from_world,
                   BuildForwardGeometry(scene, tags, options, Half(progress, 0)), nullptr,
                   Half(progress, 0.5)) {}

ForwardModel::ForwardModel(const Scene& scene, const TagSet* tags, const Camera& camera,
                           const Rigid3d& cam_from_world, std::shared_ptr<const ForwardGeometry> geometry,
                           std::shared_ptr<const PixelGeometry> pixels, const Progress& progress)
    : scene_(scene),
      tags_(tags),
      geometry_(std::move(geometry)),
      camera_(camera),
      cam_from_world_(cam_from_world),
      pixels_(std::move(pixels)) {
  if (!pixels_)
    pixels_ = std::make_shared<const PixelGeometry>(
        geometry_->tracer->TraceCamera(camera, cam_from_world, progress));
}

std::vector<Eigen::Vector3d> ForwardModel::SceneKe() const { return scene_.KnownKe(); }

ForwardResult ForwardModel::Render(const std::vector<Eigen::Vector3d>& rho,
                                   const std::vector<Eigen::Vector3d>& Ke,
                                   const std::vector<Eigen::Vector3d>* mirror_light,
                                   const ReflectedLinks* links) const {
  ForwardResult out;
  out.radiosity = geometry_->system->Solve(scene_, rho, &Ke, mirror_light, links);
  const auto emission = geometry_->system->Emission(scene_, &Ke);
  auto indirect = IndirectIrradiance(*geometry_->system, out.radiosity, emission);
  if (mirror_light)
    for (size_t i = 0; i < indirect.size(); ++i) indirect[i] += (*mirror_light)[i];
  if (links)
    for (size_t i = 0; i < indirect.size(); ++i)
      indirect[i] += links->Gather(int(i), out.radiosity.B, emission);
  out.indirect_vertex = VertexValues(geometry_->system->mesh(), indirect);
  out.pixel_irradiance = PixelIrradiance(*pixels_, out.indirect_vertex, Ke);
  out.image = RenderSynthetic(scene_, tags_, *geometry_->system, *pixels_, out.pixel_irradiance, rho, Ke);
  return out;
}

IndirectDerivatives ForwardModel::Derivatives(const std::vector<Eigen::Vector3d>& rho,
                                              const RadiositySolution& solution,
                                              const std::vector<std::vector<int>>& groups, double tolerance,
                                              const std::vector<Eigen::Vector3d>* mirror_light,
                                              const ReflectedLinks* links,
                                              const IndirectDerivatives* start) const {
  const RadiositySystem& system = *geometry_->system;
  const Mesh& mesh = system.mesh();
  const int n = system.size(), m = int(groups.size());
  IndirectDerivatives out;
  out.groups = m;
  if (m == 0) return out;
  // Right-hand sides: diag(1_k) (H + x), per element and group.
  std::vector<int> group_of(scene_.objects.size(), -1);
  for (int k = 0; k < m; ++k)
    for (int o : groups[k]) {
      if (group_of[o] >= 0) throw std::invalid_argument("Derivatives: an object in two groups");
      group_of[o] = k;
    }
  std::vector<Eigen::Vector3d> rhs(size_t(n) * m, Eigen::Vector3d::Zero());
  for (int i = 0; i < n; ++i) {
    const int k = group_of[mesh.elements[i].object];
    if (k >= 0)
      rhs[size_t(i) * m + k] = solution.H[i] + (mirror_light ? (*mirror_light)[i] : Eigen::Vector3d::Zero());
  }
  const bool warm = start && start->groups == m && start->element.size() == rhs.size();
  out.element = warm ? start->element : rhs;
  std::vector<Eigen::Vector3d>& X = out.element;
  const bool linked = links && !links->offset.empty();
  // (F + R) X at row i, every group.
  auto gather = [&](int i, Eigen::Vector3d* h) {
    std::fill(h, h + m, Eigen::Vector3d::Zero());
    for (int j = 0; j < n; ++j) {
      const double f = system.F(i, j);
      if (f == 0) continue;
      const Eigen::Vector3d* x = &X[size_t(j) * m];
      for (int k = 0; k < m; ++k) h[k] += f * x[k];
    }
    if (linked)
      for (int l = links->offset[i]; l < links->offset[i + 1]; ++l) {
        const Eigen::Vector3d w = links->weight[l].cast<double>();
        const Eigen::Vector3d* x = &X[size_t(links->source[l]) * m];
        for (int k = 0; k < m; ++k) h[k] += w.cwiseProduct(x[k]);
      }
  };
  std::vector<Eigen::Vector3d> h(m);
  std::vector<double> change(m), largest(m);
  for (out.sweeps = 1; out.sweeps <= 10000; ++out.sweeps) {
    std::fill(change.begin(), change.end(), 0.0);
    std::fill(largest.begin(), largest.end(), 1e-300);
    for (int i = 0; i < n; ++i) {
      gather(i, h.data());
      const Eigen::Vector3d& r = rho[mesh.elements[i].object];
      for (int k = 0; k < m; ++k) {
        Eigen::Vector3d& x = X[size_t(i) * m + k];
        const Eigen::Vector3d next = rhs[size_t(i) * m + k] + r.cwiseProduct(h[k]);
        change[k] = std::max(change[k], (next - x).cwiseAbs().maxCoeff());
        largest[k] = std::max(largest[k], next.cwiseAbs().maxCoeff());
        x = next;
      }
    }
    bool converged = true;
    for (int k = 0; k < m; ++k) converged = converged && change[k] <= tolerance * largest[k];
    if (converged) break;
  }
  std::vector<Eigen::Vector3d> indirect(size_t(n) * m);
  tbb::parallel_for(0, n, [&](int i) { gather(i, &indirect[size_t(i) * m]); });
  // Per vertex: the area-weighted mean of the elements around it (VertexValues).
  out.vertex.assign(size_t(mesh.vertex_count) * m, Eigen::Vector3d::Zero());
  std::vector<double> weight(mesh.vertex_count, 0.0);
  for (int i = 0; i < n; ++i)
    ForEachVertexWeight(mesh.elements[i], [&](int vertex, double w) {
      for (int k = 0; k < m; ++k) out.vertex[size_t(vertex) * m + k] += w * indirect[size_t(i) * m + k];
      weight[vertex] += w;
    });
  for (int v = 0; v < mesh.vertex_count; ++v)
    if (weight[v] > 0)
      for (int k = 0; k < m; ++k) out.vertex[size_t(v) * m + k] /= weight[v];
  return out;
}

}  // namespace lumiere
