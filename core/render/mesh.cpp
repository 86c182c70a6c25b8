#include "core/render/mesh.h"

#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>
#include <tuple>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/render/form_factor.h"

namespace lumiere {

void MeshOptions::Check() const {
  if (!(element_size > 0) || !std::isfinite(element_size))
    throw std::invalid_argument("element size must be positive (metres)");
}

std::vector<Eigen::Vector3d> Element::Points(int k) const {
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
    for (size_t pi = 0; pi < object.polygons.size() && more; ++pi) {
      const Polygon& p = object.polygons[pi];
      if (ConvexPlanarQuad(scene, p)) {
        const Eigen::Vector3d a = scene.positions[p.position[0]], b = scene.positions[p.position[1]],
                              c = scene.positions[p.position[2]], d = scene.positions[p.position[3]];
        const int nu = std::max(
            1, int(std::ceil(std::max((b - a).norm(), (c - d).norm()) / options.element_size - 1e-9)));
        const int nv = std::max(
            1, int(std::ceil(std::max((d - a).norm(), (c - b).norm()) / options.element_size - 1e-9)));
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
        const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
        const int n = std::max(1, int(std::ceil(longest / options.element_size - 1e-9)));
        const Eigen::Vector3d e1 = (b - a) / n, e2 = (c - a) / n;
        for (int i = 0; i < n && more; ++i)
          for (int j = 0; i + j < n && more; ++j) {
            const Eigen::Vector3d q = a + i * e1 + j * e2;
            add({q, q + e1, q + e2, Eigen::Vector3d::Zero()}, 3, int(pi));
            if (i + j + 1 < n) add({q + e1, q + e1 + e2, q + e2, Eigen::Vector3d::Zero()}, 3, int(pi));
          }
      }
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
  if (options.max_elements > 0) {
    const size_t count = CountElements(scene, options, options.max_elements);
    if (count > options.max_elements)
      throw LimitError("the radiosity mesh at element size " + Significant(options.element_size, 3) +
                           " m needs more than " + std::to_string(options.max_elements) + " elements (" +
                           options.max_elements_why + "; the model has " +
                           std::to_string(scene.TriangleCount()) + " triangles, each at least one element)",
                       "--max-memory raises the limit, a larger --element-size lowers the count");
  }
  Mesh mesh;
  for (size_t o = 0; o <= scene.objects.size(); ++o) mesh.object_begin.push_back(0);
  ForEachElement(scene, options, [&](Element&& e) {
    mesh.elements.push_back(std::move(e));
    return true;
  });
  // object_begin from the elements' objects (objects with no element have an empty range).
  for (const Element& e : mesh.elements) ++mesh.object_begin[e.object + 1];
  for (size_t o = 0; o < scene.objects.size(); ++o) mesh.object_begin[o + 1] += mesh.object_begin[o];
  // Shared vertices: corners within 1e-7 m of each other, of one object, on
  // elements whose normals agree within 1 degree.
  std::map<std::tuple<long long, long long, long long, int>, std::vector<std::pair<int, Eigen::Vector3d>>>
      buckets;
  for (Element& e : mesh.elements) {
    for (int c = 0; c < e.corners; ++c) {
      const Eigen::Vector3d& p = e.v[c];
      const auto key = std::make_tuple(std::llround(p.x() * 1e7), std::llround(p.y() * 1e7),
                                       std::llround(p.z() * 1e7), e.object);
      auto& bucket = buckets[key];
      int id = -1;
      for (const auto& [vertex, normal] : bucket)
        if (normal.dot(e.normal) > std::cos(M_PI / 180)) id = vertex;
      if (id < 0) {
        id = mesh.vertex_count++;
        bucket.emplace_back(id, e.normal);
      }
      e.vertex[c] = id;
    }
  }
  return mesh;
}

}  // namespace lumiere
