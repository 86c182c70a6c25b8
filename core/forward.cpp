#include "core/forward.h"

#include "core/index_map.h"

namespace lumiere {

ForwardModel::ForwardModel(const Scene& scene, const TagSet* tags, const Camera& camera,
                           const Rigid3d& cam_from_world, const ForwardOptions& options, const Progress& progress)
    : scene_(scene), tags_(tags), camera_(camera), cam_from_world_(cam_from_world) {
  options.Check();
  // Radiosity visibility against the scene alone: the tag papers are too
  // small to matter to the light transport (they are a few mm proud of their wall).
  occluders_ = std::make_unique<RayCaster>(scene);
  auto half = [&](double offset) -> Progress {
    if (!progress) return {};
    return [=](double f) { return progress(offset + 0.5 * f); };
  };
  system_ = std::make_unique<RadiositySystem>(scene, options.radiosity, occluders_.get(), half(0.0));
  tracer_ = std::make_unique<SurfaceTracer>(scene, tags, *system_, options.synthetic);
  pixels_ = tracer_->TraceCamera(camera, cam_from_world, half(0.5));
}

std::vector<Eigen::Vector3d> ForwardModel::SceneKe() const { return scene_.KnownKe(); }

ForwardResult ForwardModel::Render(const std::vector<Eigen::Vector3d>& rho, const std::vector<Eigen::Vector3d>& Ke,
                                   const std::vector<Eigen::Vector3d>* mirror_light,
                                   const ReflectedLinks* links) const {
  ForwardResult out;
  out.radiosity = system_->Solve(scene_, rho, &Ke, mirror_light, links);
  const auto emission = system_->Emission(scene_, &Ke);
  auto indirect = IndirectIrradiance(*system_, out.radiosity, emission);
  if (mirror_light)
    for (size_t i = 0; i < indirect.size(); ++i) indirect[i] += (*mirror_light)[i];
  if (links)
    for (size_t i = 0; i < indirect.size(); ++i) indirect[i] += links->Gather(int(i), out.radiosity.B, emission);
  out.indirect_vertex = VertexValues(system_->mesh(), indirect);
  out.pixel_irradiance = PixelIrradiance(pixels_, out.indirect_vertex, Ke);
  out.image = RenderSynthetic(scene_, tags_, *system_, pixels_, out.pixel_irradiance, rho, Ke);
  return out;
}

}  // namespace lumiere
