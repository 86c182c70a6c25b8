#include "core/render/mesh.h"

#include <cmath>
#include <functional>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/render/clusters.h"
#include "core/render/form_factor.h"

namespace lumiere {

void MeshOptions::Check() const {
  if (!(element_size > 0) || !std::isfinite(element_size))
    throw std::invalid_argument("element size must be positive (metres)");
}

std::vector<Eigen::Vector3d> Element::Points(int k) const {
  if (Cluster()) return ClusterPoints(faces, k);
  if (corners == 3) return TrianglePoints({v[0], v[1], v[2]}, k);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      const double s = (i + 0.5) / k, t = (j + 0.5) / k;  // bilinear in the quad
      points.push_back((1 - s) * (1 - t) * v[0] + s * (1 - t) * v[1] + s * t * v[2] + (1 - s) * t * v[3]);
    }
  return points;
}

namespace {

void Finish(Element* e) {
  Eigen::Vector3d newell = Eigen::Vector3d::Zero(), sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < e->corners; ++i) {
    newell += e->v[i].cross(e->v[(i + 1) % e->corners]);
    sum += e->v[i];
  }
  e->area = 0.5 * newell.norm();
  e->normal = newell.normalized();
  // Area centroid: of the two triangles for a quadrilateral.
  if (e->corners == 3) {
    e->centroid = sum / 3.0;
  } else {
    const double a1 = 0.5 * (e->v[1] - e->v[0]).cross(e->v[2] - e->v[0]).norm();
    const double a2 = 0.5 * (e->v[2] - e->v[0]).cross(e->v[3] - e->v[0]).norm();
    e->centroid =
        (a1 * (e->v[0] + e->v[1] + e->v[2]) + a2 * (e->v[0] + e->v[2] + e->v[3])) / (3.0 * (a1 + a2));
  }
}

bool ConvexPlanarQuad(const Scene& scene, const Polygon& p) {
  if (p.position.size() != 4 || !p.planar) return false;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d a = scene.positions[p.position[i]], b = scene.positions[p.position[(i + 1) % 4]],
                          c = scene.positions[p.position[(i + 2) % 4]];
    if ((b - a).cross(c - b).dot(p.front) <= 0) return false;
  }
  return true;
}

// The grid of a convex planar quadrilateral: nu x nv cells no longer than `size`.
std::pair<int, int> QuadGrid(const Scene& scene, const Polygon& p, double size) {
  const Eigen::Vector3d a = scene.positions[p.position[0]], b = scene.positions[p.position[1]],
                        c = scene.positions[p.position[2]], d = scene.positions[p.position[3]];
  const int nu = std::max(1, int(std::ceil(std::max((b - a).norm(), (c - d).norm()) / size - 1e-9)));
  const int nv = std::max(1, int(std::ceil(std::max((d - a).norm(), (c - b).norm()) / size - 1e-9)));
  return {nu, nv};
}

// The cuts of a triangle: n x n sub-triangles no longer than `size`.
int TriangleCuts(const Scene& scene, const Triangle& t, double size) {
  const Eigen::Vector3d a = scene.positions[t.v[0]], b = scene.positions[t.v[1]], c = scene.positions[t.v[2]];
  const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
  return std::max(1, int(std::ceil(longest / size - 1e-9)));
}

// How many elements the polygon is meshed into on its own (of any area).
size_t OwnElements(const Scene& scene, const Object& object, const Polygon& p,
                   const std::vector<int>& triangles, double size) {
  if (ConvexPlanarQuad(scene, p)) {
    const auto [nu, nv] = QuadGrid(scene, p, size);
    return size_t(nu) * nv;
  }
  size_t count = 0;
  for (int t : triangles) {
    const size_t n = TriangleCuts(scene, object.triangles[t], size);
    count += n * n;
  }
  return count;
}

// Calls `visit` with each element of non-zero area, object by object, until
// it returns false.
void ForEachElement(const Scene& scene, const MeshOptions& options,
                    const std::function<bool(Element&&)>& visit) {
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    bool more = true;
    auto add = [&](std::array<Eigen::Vector3d, 4> v, int corners, int polygon) {
      Element e;
      e.v = v;
      e.corners = corners;
      e.object = int(o);
      e.polygon = polygon;
      Finish(&e);
      if (e.area > 0 && more) more = visit(std::move(e));
    };
    // Each polygon's triangles, in one pass over the object's.
    std::vector<std::vector<int>> triangles_of(object.polygons.size());
    for (size_t t = 0; t < object.triangles.size(); ++t)
      triangles_of[object.triangles[t].polygon].push_back(int(t));
    ObjectClusters clusters;
    if (options.cluster) {
      // Polygons whose own elements would average under an eighth of a full
      // one: the regular cuts of a large triangle are a quarter or more (a
      // right isosceles triangle's a quarter), a small face's or a thin
      // strip's less (clusters.h).
      std::vector<uint8_t> small(object.polygons.size(), 0);
      const double eighth = options.element_size * options.element_size / 8;
      for (size_t pi = 0; pi < object.polygons.size(); ++pi) {
        const Polygon& p = object.polygons[pi];
        small[pi] =
            !scene.PolygonEmits(p) && !p.HasTexcoords() &&  // a texture's map needs its polygon's plane
            p.area < eighth * double(OwnElements(scene, object, p, triangles_of[pi], options.element_size));
      }
      clusters = ClusterObject(scene, object, options.element_size, small);
    }
    for (size_t pi = 0; pi < object.polygons.size() && more; ++pi) {
      if (!clusters.clustered.empty() && clusters.clustered[pi]) continue;
      const Polygon& p = object.polygons[pi];
      if (ConvexPlanarQuad(scene, p)) {
        const Eigen::Vector3d a = scene.positions[p.position[0]], b = scene.positions[p.position[1]],
                              c = scene.positions[p.position[2]], d = scene.positions[p.position[3]];
        const std::pair<int, int> grid = QuadGrid(scene, p, options.element_size);
        const int nu = grid.first, nv = grid.second;  // (a lambda below reads them: no structured binding)
        auto at = [&](int i, int j) {
          const double s = double(i) / nu, t = double(j) / nv;
          return Eigen::Vector3d((1 - s) * (1 - t) * a + s * (1 - t) * b + s * t * c + (1 - s) * t * d);
        };
        for (int i = 0; i < nu && more; ++i)
          for (int j = 0; j < nv && more; ++j)
            add({at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)}, 4, int(pi));
        continue;
      }
      for (int ti : triangles_of[pi]) {
        const Triangle& t = object.triangles[ti];
        const Eigen::Vector3d a = scene.positions[t.v[0]], b = scene.positions[t.v[1]],
                              c = scene.positions[t.v[2]];
        const int n = TriangleCuts(scene, t, options.element_size);
        const Eigen::Vector3d e1 = (b - a) / n, e2 = (c - a) / n;
        for (int i = 0; i < n && more; ++i)
          for (int j = 0; i + j < n && more; ++j) {
            const Eigen::Vector3d q = a + i * e1 + j * e2;
            add({q, q + e1, q + e2, Eigen::Vector3d::Zero()}, 3, int(pi));
            if (i + j + 1 < n) add({q + e1, q + e1 + e2, q + e2, Eigen::Vector3d::Zero()}, 3, int(pi));
          }
      }
    }
    for (size_t c = 0; c < clusters.groups.size() && more; ++c) {
      Element e = ClusterElement(int(o), clusters, c);
      if (e.area > 0) more = visit(std::move(e));
    }
    for (int f : clusters.leftover) {
      const ClusterFace& face = clusters.faces[f];
      add({face.v[0].cast<double>(), face.v[1].cast<double>(), face.v[2].cast<double>(),
           Eigen::Vector3d::Zero()},
          3, clusters.polygon[f]);
    }
    if (!more) return;
  }
}

}  // namespace

size_t CountElements(const Scene& scene, const MeshOptions& options, size_t stop_after) {
  options.Check();
  size_t count = 0;
  ForEachElement(scene, options, [&](Element&&) { return ++count <= stop_after; });
  return count;
}

Mesh BuildMesh(const Scene& scene, const MeshOptions& options) {
  options.Check();
  Mesh mesh;
  for (size_t o = 0; o <= scene.objects.size(); ++o) mesh.object_begin.push_back(0);
  // Counted as they are made: refused at the first element over the limit,
  // having stored no more than the limit (one pass: the clusters are not
  // grown twice).
  bool over = false;
  ForEachElement(scene, options, [&](Element&& e) {
    if (options.max_elements > 0 && mesh.elements.size() >= options.max_elements) return !(over = true);
    mesh.elements.push_back(std::move(e));
    return true;
  });
  if (over)
    throw LimitError("the radiosity mesh at element size " + Significant(options.element_size, 3) +
                         " m needs more than " + std::to_string(options.max_elements) + " elements (" +
                         options.max_elements_why + "; the model has " +
                         std::to_string(scene.TriangleCount()) + " triangles)",
                     "--max-memory raises the limit, a larger --element-size lowers the count");
  // object_begin from the elements' objects (objects with no element have an empty range).
  for (const Element& e : mesh.elements) ++mesh.object_begin[e.object + 1];
  for (size_t o = 0; o < scene.objects.size(); ++o) mesh.object_begin[o + 1] += mesh.object_begin[o];
  // Shared vertices: corners within 1e-7 m of each other, of one object, on
  // elements whose normals agree within 1 degree; a cluster's faces' corners
  // among the object's clusters' faces whose fronts agree within
  // kClusterCone (a curved surface interpolates across its clusters).
  using Key = std::tuple<long long, long long, long long, int>;
  struct KeyHash {
    size_t operator()(const Key& k) const {
      return std::hash<long long>()(std::get<0>(k) * 73856093LL ^ std::get<1>(k) * 19349663LL ^
                                    std::get<2>(k) * 83492791LL ^ std::get<3>(k));
    }
  };
  std::unordered_map<Key, std::vector<std::pair<int, Eigen::Vector3d>>, KeyHash> buckets;
  auto share = [&](const Eigen::Vector3d& p, int group, const Eigen::Vector3d& front, double agree) {
    const Key key{std::llround(p.x() * 1e7), std::llround(p.y() * 1e7), std::llround(p.z() * 1e7), group};
    auto& bucket = buckets[key];
    int id = -1;
    for (const auto& [vertex, normal] : bucket)
      if (normal.dot(front) > agree) id = vertex;
    if (id < 0) {
      id = mesh.vertex_count++;
      bucket.emplace_back(id, front);
    }
    return id;
  };
  const int objects = int(scene.objects.size());
  for (Element& e : mesh.elements) {
    for (ClusterFace& f : e.faces) {
      const Eigen::Vector3f cross = (f.v[1] - f.v[0]).cross(f.v[2] - f.v[0]);
      const Eigen::Vector3d front = cross.cast<double>().normalized();
      for (int c = 0; c < 3; ++c)
        f.vertex[c] = share(f.v[c].cast<double>(), objects + e.object, front, std::cos(kClusterCone));
    }
    if (e.Cluster()) continue;
    for (int c = 0; c < e.corners; ++c) e.vertex[c] = share(e.v[c], e.object, e.normal, std::cos(M_PI / 180));
  }
  return mesh;
}

}  // namespace lumiere
