// Ray casting against the scene's triangles with Embree 3 (robust scene
// flag), for the index map, visibility and the final gather. Surfaces are
// labelled: the scene's objects are 0..N-1, then any extra polygons (the tags'
// paper squares) in the order given.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/scene.h"

namespace lumiere {

// A planar polygon that is not in scene.obj but occludes and is seen (a tag's
// paper). Vertices counter-clockwise seen from its front.
struct ExtraSurface {
  std::vector<Eigen::Vector3d> loop;
};

struct RayHit {
  double t = 0;         // distance along the (unit) direction, metres
  int surface = -1;     // object index, or N + extra index
  int triangle = -1;    // index into RayCaster::triangles()
  bool front = true;    // the ray arrived on the surface's front side
  Eigen::Vector3d normal;  // unit geometric normal of the front
  Eigen::Vector2d barycentric;  // (u, v) of the hit in the triangle (Embree's convention)
};

class RayCaster {
 public:
  explicit RayCaster(const Scene& scene, const std::vector<ExtraSurface>& extra = {});
  struct Tri {
    std::array<Eigen::Vector3d, 3> v;
    int surface = -1;
  };
  // Labelled triangles of any provenance (radiosity elements, say).
  RayCaster(std::vector<Tri> triangles, int surface_count);
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // The nearest hit along origin + t * direction, t in (t_near, t_far).
  std::optional<RayHit> Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  double t_near = 0.0, double t_far = 1e30) const;
  // Whether anything lies along the segment (t_near, t_far).
  bool Occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double t_near,
                double t_far) const;

  const std::vector<Tri>& triangles() const { return triangles_; }
  int surface_count() const { return surface_count_; }

  // Rays traced so far (Intersect and Occluded calls) by every RayCaster of
  // the process, on every thread. Each thread counts its own (one
  // uncontended increment per ray); the sum is exact once the threads that
  // traced are idle or ended. A stage's rays: the difference of two readings.
  static uint64_t RaysTraced();

 private:
  void Build();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<Tri> triangles_;
  int surface_count_ = 0;
};

}  // namespace lumiere
