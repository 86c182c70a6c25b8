// The synthetic image (docs/method.md, "Final image"): the radiance each
// pixel of the registered camera sees, from the radiosity solution, with the
// emitters' direct light computed per pixel (analytic point-to-polygon form
// factors with sampled visibility: sharp shadows where elements would blur
// them) and the indirect light from the elements.
//
//   L(pixel) = Ke (front of an emitter) + rho / pi * (H_direct(x) + H_indirect(element))
//
// PixelGeometry holds everything that depends on geometry alone (each
// pixel's primary hit, its element and its emitters' form factors), so the
// inverse re-synthesises for new reflectances without a ray.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/bundle.h"
#include "core/io/image.h"
#include "core/render/radiosity.h"

namespace lumiere {

struct SyntheticOptions {
  int emitter_samples = 4;  // k: k^2 stratified visibility rays to each emitter polygon per pixel
  void Check() const;
};

struct PixelGeometry {
  int width = 0, height = 0;
  // The radiosity element seen through the pixel centre (for a tag paper,
  // the element it lies on), -1 none; its object, -1 none, -2 a tag paper.
  std::vector<int> element;
  std::vector<int> object;
  // Indirect light is interpolated linearly over the hit triangle of the
  // element from the mesh vertices' values: three vertices per pixel, and the
  // barycentric weights of the second and third (the first's is 1 - both).
  std::vector<std::array<int, 3>> vertex;
  std::vector<std::array<float, 2>> weight;
  std::vector<uint8_t> front;
  // Per pixel, per emitter object (in `emitters` order): the unoccluded-
  // fraction-weighted form factor to that object's emitting polygons. Direct
  // irradiance = sum_e pi Ke_e g_e.
  std::vector<int> emitters;  // object indices
  std::vector<float> g;       // width * height * emitters.size()
};

class RayCaster;
class OccluderPlanes;

struct SurfaceHit {
  Eigen::Vector3d point;  // just off the surface, on its front
  // The unit shading normal: the face's corner normals (OBJ `vn`)
  // interpolated at the point where every corner of its polygon has one,
  // else the element's (flat) normal.
  Eigen::Vector3d normal;
  Eigen::Vector3d face;  // the unit geometric normal of the face hit (what blocks light from behind it)
};

// Rays into the scene's radiosity elements and tag papers: fills one entry of
// a PixelGeometry (element, object, interpolation, emitters' form factors)
// per ray, for camera rays and for the ladder's secondary rays (mirror
// reflections: core/inverse/specular.h) alike. A PixelGeometry of W x 1 entries
// holds W rays of any origin.
class SurfaceTracer {
 public:
  SurfaceTracer(const Scene& scene, const TagSet* tags, const RadiositySystem& system,
                const SyntheticOptions& options);
  // Over any mesh of the scene's elements (hierarchical radiosity's: core/render/hierarchical.h).
  SurfaceTracer(const Scene& scene, const TagSet* tags, const Mesh& mesh, const SyntheticOptions& options);
  ~SurfaceTracer();
  SurfaceTracer(const SurfaceTracer&) = delete;
  SurfaceTracer& operator=(const SurfaceTracer&) = delete;

  // An empty geometry of width x height entries.
  PixelGeometry Allocate(int width, int height) const;
  // Entry i of `g` from the first surface along origin + t d (t > t_near, d
  // unit); the hit's point and normal, nullopt when it hits nothing, a back
  // or a tag paper's back.
  std::optional<SurfaceHit> Trace(const Eigen::Vector3d& origin, const Eigen::Vector3d& d, double t_near,
                                  PixelGeometry* g, size_t i) const;
  // The first surface along origin + t d (t > t_near, d unit) seen from its
  // front, with its shading normal (a tag paper's own normal), nullopt for
  // none or a back: what Trace finds, without the pixel geometry.
  std::optional<SurfaceHit> Shade(const Eigen::Vector3d& origin, const Eigen::Vector3d& d,
                                  double t_near = 0.0) const;
  // The radiosity element first seen along origin + t d (t > t_near, d
  // unit) from its front, past tag papers (a paper lies on its element);
  // -1 for none or a back.
  int ElementAlong(const Eigen::Vector3d& origin, const Eigen::Vector3d& d, double t_near = 0.0) const;
  // Every pixel centre of the camera.
  PixelGeometry TraceCamera(const Camera& camera, const Rigid3d& cam_from_world,
                            const Progress& progress = {}) const;
  const RayCaster& shadows() const { return *shadows_; }
  const std::vector<int>& emitters() const { return emitters_; }
  // Whether object o emits (Scene::ObjectEmits, kept: that looks at every polygon).
  bool Emits(int o) const { return emits_[o] != 0; }

 private:
  struct EmitterPolygon;
  const Mesh& mesh_;
  std::unique_ptr<RayCaster> surfaces_, shadows_;
  // Which shadow rays something can block (core/geometry/raycaster.h): the others are
  // not cast, with the same visibility.
  std::unique_ptr<OccluderPlanes> planes_;
  std::vector<std::array<int, 3>> tri_vertices_;  // the mesh vertices of each triangle's corners
  // The smooth-shaded faces as read (Scene::shading_faces; their surface the
  // object) and their corners' unit normals; none where the scene has none.
  std::unique_ptr<RayCaster> shading_;
  std::vector<std::array<Eigen::Vector3f, 3>> shading_normals_;
  void ShadingFaces(const Scene& scene);
  // The shading normal where the ray origin + t d meets `object` (flat: the
  // element's normal there): the corner normals of the face as read that
  // the ray meets within the merge's flattening of t, interpolated.
  Eigen::Vector3d ShadingNormal(int object, const Eigen::Vector3d& origin, const Eigen::Vector3d& d, double t,
                                const Eigen::Vector3d& flat) const;
  std::vector<int> emitters_;
  std::vector<uint8_t> emits_;  // per object
  std::vector<EmitterPolygon> polygons_;
};

PixelGeometry ComputePixelGeometry(const Scene& scene, const TagSet* tags, const RadiositySystem& system,
                                   const Camera& camera, const Rigid3d& cam_from_world,
                                   const SyntheticOptions& options, const Progress& progress = {});

// The indirect irradiance per element, sum_j F_ij (B_j - E_j), and per mesh
// vertex (the area-weighted mean of the elements around it).
std::vector<Eigen::Vector3d> IndirectIrradiance(const RadiositySystem& system,
                                                const RadiositySolution& solution,
                                                const std::vector<Eigen::Vector3d>& emission);
std::vector<Eigen::Vector3d> VertexValues(const Mesh& mesh, const std::vector<Eigen::Vector3d>& per_element);

// Irradiance reaching each pixel's surface point (RGB), for reflectances
// `rho` and emitter radiances `Ke` (per object). In floats, as the image
// is: the inverse holds one or two of these per pixel (the memory goal).
std::vector<Eigen::Vector3f> PixelIrradiance(const PixelGeometry& geometry,
                                             const std::vector<Eigen::Vector3d>& indirect_per_vertex,
                                             const std::vector<Eigen::Vector3d>& Ke);

// The synthetic radiance image (RGB, unit of Ke). Tag papers get the mean of
// their white and black albedo (half the cells are black); empty pixels 0.
// Without `emission`, emitters show only what they reflect.
Image RenderSynthetic(const Scene& scene, const TagSet* tags, const RadiositySystem& system,
                      const PixelGeometry& geometry, const std::vector<Eigen::Vector3f>& irradiance,
                      const std::vector<Eigen::Vector3d>& rho, const std::vector<Eigen::Vector3d>& Ke,
                      bool emission = true);
Image RenderSynthetic(const Scene& scene, const TagSet* tags, const Mesh& mesh, const PixelGeometry& geometry,
                      const std::vector<Eigen::Vector3f>& irradiance, const std::vector<Eigen::Vector3d>& rho,
                      const std::vector<Eigen::Vector3d>& Ke, bool emission = true);

}  // namespace lumiere
