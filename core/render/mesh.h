// Meshing for radiosity: a planar convex quadrilateral becomes a grid of
// quadrilateral elements, any other polygon its triangles split regularly;
// no element edge is longer than `element_size`. Small faces of one object
// that turn by little become clusters (core/render/clusters.h), one element
// each, so that the count follows the element size, not the tessellation.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/scene.h"

namespace lumiere {

struct MeshOptions {
  double element_size = 0.3;  // metres, the longest element edge
  // BuildMesh refuses (LimitError) a mesh of more elements, counted as they
  // are made (no more than this many are stored); 0: no limit.
  // `max_elements_why` says where it comes from.
  size_t max_elements = 0;
  std::string max_elements_why;
  // Group small faces into clusters; false: each face is at least one
  // element (the roots hierarchical radiosity refines).
  bool cluster = true;
  void Check() const;
};

// A face a cluster element stands for: one triangle of the model.
struct ClusterFace {
  std::array<Eigen::Vector3f, 3> v;       // counter-clockwise seen from the front
  std::array<int, 3> vertex{-1, -1, -1};  // shared mesh vertices of its corners
  float area = 0;
};

struct Element {
  std::array<Eigen::Vector3d, 4> v;  // counter-clockwise seen from the front
  int corners = 3;                   // 3 (triangle) or 4 (quadrilateral)
  Eigen::Vector3d centroid;
  Eigen::Vector3d normal;  // unit, the front
  double area = 0;
  int object = 0;                             // index into Scene::objects
  int polygon = 0;                            // index into Object::polygons
  std::array<int, 4> vertex{-1, -1, -1, -1};  // shared mesh vertices of its corners
  // A cluster's faces (core/render/clusters.h), where rays meet it and its
  // points lie; v is then its planar proxy (what form factors integrate
  // over: area is the proxy's, the faces' area projected onto its plane) and
  // centroid a point on a face. Empty: the element is the polygon v.
  std::vector<ClusterFace> faces;
  bool Cluster() const { return !faces.empty(); }

  // k^2 points stratified over the element (a k x k grid of cell centres on a
  // quadrilateral, the centroids of the k^2 sub-triangles on a triangle, a
  // cluster's by area over its faces).
  std::vector<Eigen::Vector3d> Points(int k) const;
};

struct Mesh {
  std::vector<Element> elements;
  // Corners of elements of the same object that coincide and face the same
  // way are one vertex (for interpolating element values across a surface).
  int vertex_count = 0;
  // Elements of object o are [object_begin[o], object_begin[o + 1]).
  std::vector<int> object_begin;
};

// Calls visit(vertex, weight) for each mesh vertex an element's value
// spreads to: its corners, or a cluster's faces' corners, by area.
template <class Visit>
void ForEachVertexWeight(const Element& e, Visit&& visit) {
  if (e.Cluster()) {
    for (const ClusterFace& f : e.faces)
      for (int c = 0; c < 3; ++c) visit(f.vertex[c], double(f.area));
    return;
  }
  for (int c = 0; c < e.corners; ++c) visit(e.vertex[c], e.area);
}

Mesh BuildMesh(const Scene& scene, const MeshOptions& options);

// How many elements BuildMesh makes, counting no further than stop_after + 1
// (no element is stored).
size_t CountElements(const Scene& scene, const MeshOptions& options, size_t stop_after = SIZE_MAX);

}  // namespace lumiere
