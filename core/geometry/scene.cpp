#include "core/geometry/scene.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace lumiere {

bool Polygon::HasTexcoords() const {
  return !texcoord.empty() && std::all_of(texcoord.begin(), texcoord.end(), [](int t) { return t >= 0; });
}

double Object::Area() const {
  double a = 0;
  for (const Polygon& p : polygons) a += p.area;
  return a;
}

std::optional<int> Scene::FindObject(const std::string& name) const {
  for (size_t i = 0; i < objects.size(); ++i)
    if (objects[i].name == name) return int(i);
  return std::nullopt;
}

std::optional<int> Scene::FindMaterial(const std::string& name) const {
  for (size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == name) return int(i);
  return std::nullopt;
}

const Material* Scene::MaterialOf(const Polygon& polygon) const {
  if (polygon.material < 0 || polygon.material >= int(materials.size())) return nullptr;
  return &materials[polygon.material];
}

bool Scene::PolygonEmits(const Polygon& polygon) const {
  const Material* m = MaterialOf(polygon);
  return m && m->IsEmitter();
}

bool Scene::ObjectEmits(const Object& object) const {
  return std::any_of(object.polygons.begin(), object.polygons.end(),
                     [&](const Polygon& p) { return PolygonEmits(p); });
}

bool Scene::ObjectKeUnknown(const Object& object) const {
  return std::any_of(object.polygons.begin(), object.polygons.end(), [&](const Polygon& p) {
    const Material* m = MaterialOf(p);
    return m && m->ke_unknown;
  });
}

std::vector<Eigen::Vector3d> Scene::KnownKe() const {
  std::vector<Eigen::Vector3d> ke(objects.size(), Eigen::Vector3d::Zero());
  for (size_t o = 0; o < objects.size(); ++o)
    for (const Polygon& p : objects[o].polygons)
      if (const Material* m = MaterialOf(p); m && !m->ke_unknown && m->Ke.maxCoeff() > 0) ke[o] = m->Ke;
  return ke;
}

std::vector<ShadingFace> CornerNormalFaces(const Scene& scene) {
  std::vector<ShadingFace> faces;
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    const Object& object = scene.objects[o];
    for (const Triangle& t : object.triangles) {
      const Polygon& p = object.polygons[t.polygon];
      if (p.normal.empty() || std::find(p.normal.begin(), p.normal.end(), -1) != p.normal.end()) continue;
      ShadingFace f;
      f.object = int(o);
      bool found = true;
      for (int c = 0; c < 3; ++c) {
        const size_t k = std::find(p.position.begin(), p.position.end(), t.v[c]) - p.position.begin();
        found = found && k < p.normal.size();
        f.position[c] = t.v[c], f.normal[c] = found ? p.normal[k] : -1;
      }
      // Corner normals far from the face's own say no curve the face could
      // sample (a box exported smooth-shaded: 54.7 degrees): shaded flat.
      const Eigen::Vector3d a = scene.positions[t.v[0]], b = scene.positions[t.v[1]],
                            c = scene.positions[t.v[2]];
      const Eigen::Vector3d own = (b - a).cross(c - a).normalized();
      for (int k = 0; k < 3 && found; ++k)
        found = scene.normals[f.normal[k]].normalized().dot(own) >= std::cos(kMaxShadingTilt);
      if (found) faces.push_back(f);
    }
  }
  return faces;
}

size_t Scene::TriangleCount() const {
  size_t n = 0;
  for (const Object& o : objects) n += o.triangles.size();
  return n;
}

Eigen::AlignedBox3d Scene::Bounds() const {
  Eigen::AlignedBox3d box;
  for (const Object& o : objects)
    for (const Polygon& p : o.polygons)
      for (int i : p.position) box.extend(positions[i]);
  return box;
}

Eigen::Vector3d NewellNormal(const std::vector<Eigen::Vector3d>& loop) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < loop.size(); ++i) n += loop[i].cross(loop[(i + 1) % loop.size()]);
  return n;
}

namespace {

// The loop projected onto the plane of its Newell normal, and the area
// tolerance (of the loop's squared extent) that the turns are judged with.
struct PlaneLoop {
  std::vector<Eigen::Vector2d> p;
  double area_eps = 0;
  bool ok = false;  // false: fewer than 3 vertices or no area

  explicit PlaneLoop(const std::vector<Eigen::Vector3d>& loop) {
    const int n = int(loop.size());
    if (n < 3) return;
    const Eigen::Vector3d normal = NewellNormal(loop);
    if (!(normal.norm() > 0)) return;
    // Project onto the plane spanned by (u, w) with u x w = normal direction.
    const Eigen::Vector3d z = normal.normalized();
    const Eigen::Vector3d u = z.unitOrthogonal();
    const Eigen::Vector3d w = z.cross(u);
    p.resize(n);
    for (int i = 0; i < n; ++i) p[i] = {loop[i].dot(u), loop[i].dot(w)};
    double extent2 = 0;
    for (int i = 1; i < n; ++i) extent2 = std::max(extent2, (p[i] - p[0]).squaredNorm());
    area_eps = 1e-12 * extent2;
    ok = true;
  }
  double Turn(int a, int b, int c) const {
    return (p[b] - p[a]).x() * (p[c] - p[a]).y() - (p[b] - p[a]).y() * (p[c] - p[a]).x();
  }
  // No vertex farther than 1e-6 of the loop's extent inside the line through
  // its neighbours (the turn is that distance times their distance): a
  // polygon of many vertices written with 7 decimals is convex.
  bool Convex() const {
    const int n = int(p.size());
    const double tolerance = 1e-6 * std::sqrt(area_eps / 1e-12);
    for (int i = 0; i < n; ++i) {
      const int a = (i + n - 1) % n, c = (i + 1) % n;
      if (Turn(a, i, c) < -std::max(area_eps, tolerance * (p[c] - p[a]).norm())) return false;
    }
    return true;
  }
};

}  // namespace

bool IsConvexLoop(const std::vector<Eigen::Vector3d>& loop) {
  const PlaneLoop plane(loop);
  return plane.ok && plane.Convex();
}

std::vector<std::array<int, 3>> TriangulateLoop(const std::vector<Eigen::Vector3d>& loop) {
  std::vector<std::array<int, 3>> triangles;
  const PlaneLoop plane(loop);
  if (!plane.ok) return triangles;
  const int n = int(loop.size());
  const std::vector<Eigen::Vector2d>& p = plane.p;
  const double area_eps = plane.area_eps;
  auto cross2 = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
    return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  };
  auto emit = [&](int a, int b, int c) {
    if (cross2(p[a], p[b], p[c]) > area_eps) triangles.push_back({a, b, c});
  };
  if (plane.Convex()) {  // every vertex an ear: ear clipping's fan from the last vertex
    for (int i = 0; i + 3 < n; ++i) emit(n - 1, i, i + 1);
    emit(n - 3, n - 2, n - 1);
    return triangles;
  }
  const double same_eps = area_eps;  // (1e-6 of the extent)^2
  auto same = [&](int i, int j) { return (p[i] - p[j]).squaredNorm() <= same_eps; };
  std::vector<int> remaining(n);
  std::iota(remaining.begin(), remaining.end(), 0);
  while (remaining.size() > 3) {
    const int m = int(remaining.size());
    int ear = -1;
    for (int k = 0; k < m && ear < 0; ++k) {
      const int a = remaining[(k + m - 1) % m], b = remaining[k], c = remaining[(k + 1) % m];
      const double turn = cross2(p[a], p[b], p[c]);
      if (turn < -area_eps) continue;  // reflex vertex
      bool empty = true;
      for (int j : remaining) {
        if (j == a || j == b || j == c) continue;
        // A vertex at one of the ear's corners (the two ends of a bridge to a
        // hole, written as one loop) touches the ear without entering it.
        if (same(j, a) || same(j, b) || same(j, c)) continue;
        // Inside or on the boundary of triangle (a, b, c)?
        if (cross2(p[a], p[b], p[j]) >= -area_eps && cross2(p[b], p[c], p[j]) >= -area_eps &&
            cross2(p[c], p[a], p[j]) >= -area_eps && turn > area_eps) {
          empty = false;
          break;
        }
      }
      if (empty) ear = k;
    }
    if (ear < 0) ear = 0;  // self-intersecting loop: clip anyway (documented in obj_reader.h)
    const int a = remaining[(ear + m - 1) % m], b = remaining[ear], c = remaining[(ear + 1) % m];
    emit(a, b, c);
    remaining.erase(remaining.begin() + ear);
  }
  emit(remaining[0], remaining[1], remaining[2]);
  return triangles;
}

}  // namespace lumiere
