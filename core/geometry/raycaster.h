// Ray casting against the scene's triangles with Embree 3 (robust scene
// flag), for the index map, visibility and the final gather. Surfaces are
// labelled: the scene's objects are 0..N-1, then any extra polygons (the tags'
// paper squares) in the order given.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/geometry/scene.h"

namespace lumiere {

// A planar polygon that is not in scene.obj but occludes and is seen (a tag's
// paper). Vertices counter-clockwise seen from its front.
struct ExtraSurface {
  std::vector<Eigen::Vector3d> loop;
};

struct RayHit {
  double t = 0;                 // distance along the (unit) direction, metres
  int surface = -1;             // object index, or N + extra index
  int triangle = -1;            // index into RayCaster::triangles()
  bool front = true;            // the ray arrived on the surface's front side
  Eigen::Vector3d normal;       // unit geometric normal of the front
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

// A conservative test, without casting a ray, of whether any of a caster's
// triangles can meet a segment from one point set to another (a receiver's
// ray origins and an emitter's ray targets, say). A segment meets a
// triangle's plane between its ends only when its ends lie strictly on
// opposite sides of it, or both on it; it meets the triangle only where the
// bounding box of both sets overlaps the triangle's; and it meets none of a
// surface's triangles when all the points lie strictly in front of one of
// that surface's supporting planes (the plane of one of its triangles with
// all of its vertices behind or on it: a face of a convex block). Where no
// triangle passes the three tests, every segment between the sets is
// unoccluded (hits at the ends themselves, which the rays' t_near and t_far
// margins leave out, aside). The sides of a set are kept as bit sets over the
// triangles, so a pair costs a few word operations per 64 triangles; above
// kMaxTriangles the test is off (MayOcclude always true).
class OccluderPlanes {
 public:
  static constexpr size_t kMaxTriangles = 4096;
  explicit OccluderPlanes(const RayCaster& caster);

  // Which side of each triangle's plane the points of a set lie on (a point
  // within kOnPlane metres of a plane is on it).
  struct Sides {
    std::vector<uint64_t> front, behind, on;  // one bit per triangle: some point there
    Eigen::AlignedBox3d box;
  };
  static constexpr double kOnPlane = 1e-9;
  Sides Classify(const std::vector<Eigen::Vector3d>& points) const;
  // Whether a triangle may meet a segment from a point of `a` to one of `b`.
  bool MayOcclude(const Sides& a, const Sides& b) const;

 private:
  bool enabled_ = false;
  size_t words_ = 0;
  std::vector<Eigen::Vector3d> normal_;
  std::vector<double> offset_;  // the plane n . x = offset
  std::vector<Eigen::AlignedBox3d> box_;
  std::vector<int> surface_;                       // per triangle
  std::vector<std::vector<uint64_t>> supporting_;  // per surface: its supporting planes' triangles
};

}  // namespace lumiere
