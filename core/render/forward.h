// The forward model of one registered view: the radiosity system of the
// scene and the view's pixel geometry, both computed once; Render() then
// gives the synthetic image for any reflectances and emitter radiances in
// milliseconds (a Gauss-Seidel solve and per-pixel arithmetic). What depends
// on the scene alone (ForwardGeometry) and on the view (PixelGeometry) can be
// shared by the models of several photos of one scene (a warm service's
// recoveries: pipeline/recover.h, RecoverCache).
#pragma once

#include <memory>
#include <vector>

#include "core/geometry/raycaster.h"
#include "core/io/bundle.h"
#include "core/render/radiosity.h"
#include "core/render/synthetic.h"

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

// The derivatives of a solution's indirect irradiance with respect to the
// reflectances of groups of objects (the joint diffuse solver,
// core/inverse/inverse.h). The radiosity system B = E + diag(rho) (x + (F + R) B),
// x the mirrors' light (`mirror_light`) and R the mirrors' links, gives for
// the rho of group k (channel by channel: the channels do not mix)
//   dB/drho_k = (I - diag(rho) (F + R))^-1 diag(1_k) (H + x),  H = (F + R) B,
// one solve of the same system with another right-hand side per group, all
// groups in one Gauss-Seidel over F's rows; the indirect irradiance moves by
// (F + R) dB/drho_k (the emission and the mirrors' light do not depend on rho).
struct IndirectDerivatives {
  int groups = 0;
  std::vector<Eigen::Vector3d> element;  // dB/drho per element and group: [i * groups + k]
  std::vector<Eigen::Vector3d> vertex;   // d(indirect irradiance)/drho per mesh vertex and group
  int sweeps = 0;                        // Gauss-Seidel sweeps taken
  // d(indirect irradiance)/drho_k at entry i of a geometry (its interpolation
  // over the hit triangle, as PixelIrradiance); zero where it has no element.
  Eigen::Vector3d At(const PixelGeometry& g, size_t i, int k) const {
    if (g.element[i] < 0 || !g.front[i]) return Eigen::Vector3d::Zero();
    const double u = g.weight[i][0], v = g.weight[i][1];
    return (1 - u - v) * vertex[size_t(g.vertex[i][0]) * groups + k] +
           u * vertex[size_t(g.vertex[i][1]) * groups + k] + v * vertex[size_t(g.vertex[i][2]) * groups + k];
  }
};

// What a forward model computes from the scene, its tags and the options
// alone: the occluders, the radiosity system (the mesh and its form
// factors) and the surface tracer.
struct ForwardGeometry {
  std::unique_ptr<RayCaster> occluders;
  std::unique_ptr<RadiositySystem> system;
  std::unique_ptr<SurfaceTracer> tracer;
};
std::shared_ptr<const ForwardGeometry> BuildForwardGeometry(const Scene& scene, const TagSet* tags,
                                                            const ForwardOptions& options,
                                                            const Progress& progress = {});

class ForwardModel {
 public:
  ForwardModel(const Scene& scene, const TagSet* tags, const Camera& camera, const Rigid3d& cam_from_world,
               const ForwardOptions& options, const Progress& progress = {});
  // From a geometry built for this scene, tags and options, and the view's
  // pixel geometry when it is known already (traced otherwise).
  ForwardModel(const Scene& scene, const TagSet* tags, const Camera& camera, const Rigid3d& cam_from_world,
               std::shared_ptr<const ForwardGeometry> geometry, std::shared_ptr<const PixelGeometry> pixels,
               const Progress& progress = {});

  // rho and Ke per object (Ke used only where the material emits).
  // `mirror_light`: irradiance per element reflected by confirmed mirrors
  // (core/inverse/specular.h), lit as direct light and interpolated over the pixels
  // like the indirect light. `links`: the light the rest of the room
  // reflects, reflected again by those mirrors (radiosity.h ReflectedLinks),
  // part of the radiosity system and of the indirect light.
  ForwardResult Render(const std::vector<Eigen::Vector3d>& rho, const std::vector<Eigen::Vector3d>& Ke,
                       const std::vector<Eigen::Vector3d>* mirror_light = nullptr,
                       const ReflectedLinks* links = nullptr) const;

  // IndirectDerivatives at `solution` (rendered with these rho, mirror light
  // and links) for `groups` (object indices per group). Gauss-Seidel stops
  // when no group's dB moves by more than `tolerance` x its largest value;
  // `start` (an earlier call's, same groups) is its first guess.
  IndirectDerivatives Derivatives(const std::vector<Eigen::Vector3d>& rho, const RadiositySolution& solution,
                                  const std::vector<std::vector<int>>& groups, double tolerance,
                                  const std::vector<Eigen::Vector3d>* mirror_light = nullptr,
                                  const ReflectedLinks* links = nullptr,
                                  const IndirectDerivatives* start = nullptr) const;

  // Ke per object from the scene's materials (0 where unknown or not emitting).
  std::vector<Eigen::Vector3d> SceneKe() const;

  const RadiositySystem& system() const { return *geometry_->system; }
  const PixelGeometry& pixels() const { return *pixels_; }
  // For secondary rays (mirror reflections, core/inverse/specular.h).
  const SurfaceTracer& tracer() const { return *geometry_->tracer; }
  // For the models of other photos of the scene.
  const std::shared_ptr<const ForwardGeometry>& geometry() const { return geometry_; }
  const std::shared_ptr<const PixelGeometry>& shared_pixels() const { return pixels_; }
  const TagSet* tags() const { return tags_; }
  const Camera& camera() const { return camera_; }
  const Rigid3d& cam_from_world() const { return cam_from_world_; }
  const Scene& scene() const { return scene_; }

 private:
  const Scene& scene_;
  const TagSet* tags_;
  std::shared_ptr<const ForwardGeometry> geometry_;
  Camera camera_;
  Rigid3d cam_from_world_;
  std::shared_ptr<const PixelGeometry> pixels_;
};

}  // namespace lumiere
