// The forward model of one registered view: the radiosity system of the
// scene and the view's pixel geometry, both computed once; Render() then
// gives the synthetic image for any reflectances and emitter radiances in
// milliseconds (a Gauss-Seidel solve and per-pixel arithmetic).
#pragma once

#include <memory>
#include <vector>

#include "core/bundle.h"
#include "core/radiosity.h"
#include "core/raycaster.h"
#include "core/synthetic.h"

namespace lumiere {

struct ForwardOptions {
  RadiosityOptions radiosity;
  SyntheticOptions synthetic;
  void Check() const {
    radiosity.Check();
    synthetic.Check();
  }
};

struct ForwardResult {
  RadiositySolution radiosity;
  std::vector<Eigen::Vector3f> pixel_irradiance;  // per pixel (RGB)
  std::vector<Eigen::Vector3d> indirect_vertex;   // indirect irradiance per mesh vertex (for secondary hits)
  Image image;                                    // radiance (unit of Ke)
};

class ForwardModel {
 public:
  ForwardModel(const Scene& scene, const TagSet* tags, const Camera& camera, const Rigid3d& cam_from_world,
               const ForwardOptions& options, const Progress& progress = {});

  // rho and Ke per object (Ke used only where the material emits).
  // `mirror_light`: irradiance per element reflected by confirmed mirrors
  // (core/specular.h), lit as direct light and interpolated over the pixels
  // like the indirect light. `links`: the light the rest of the room
  // reflects, reflected again by those mirrors (radiosity.h ReflectedLinks),
  // part of the radiosity system and of the indirect light.
  ForwardResult Render(const std::vector<Eigen::Vector3d>& rho, const std::vector<Eigen::Vector3d>& Ke,
                       const std::vector<Eigen::Vector3d>* mirror_light = nullptr,
                       const ReflectedLinks* links = nullptr) const;

  // Ke per object from the scene's materials (0 where unknown or not emitting).
  std::vector<Eigen::Vector3d> SceneKe() const;

  const RadiositySystem& system() const { return *system_; }
  const PixelGeometry& pixels() const { return pixels_; }
  // For secondary rays (mirror reflections, core/specular.h).
  const SurfaceTracer& tracer() const { return *tracer_; }
  const TagSet* tags() const { return tags_; }
  const Camera& camera() const { return camera_; }
  const Rigid3d& cam_from_world() const { return cam_from_world_; }
  const Scene& scene() const { return scene_; }

 private:
  const Scene& scene_;
  const TagSet* tags_;
  std::unique_ptr<RayCaster> occluders_;
  std::unique_ptr<RadiositySystem> system_;
  std::unique_ptr<SurfaceTracer> tracer_;
  Camera camera_;
  Rigid3d cam_from_world_;
  PixelGeometry pixels_;
};

}  // namespace lumiere
