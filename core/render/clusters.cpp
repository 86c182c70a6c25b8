#include "core/render/clusters.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>

namespace lumiere {
namespace {

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  void Add(const Eigen::Vector3d& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void Add(const Box& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  double Diagonal() const { return (hi - lo).norm(); }
};

// The proxy of faces whose area-weighted front sum is `sum` (its length the
// area they project onto their mean plane): a rectangle of that area in the
// mean plane through `on`, along the principal axes of the corners' spread,
// centred on the area centroid's projection.
void Proxy(const std::vector<ClusterFace>& faces, const Eigen::Vector3d& sum, const Eigen::Vector3d& centroid,
           const Eigen::Vector3d& on, Element* e) {
  const double projected = sum.norm();
  const Eigen::Vector3d n = sum / projected;
  const Eigen::Vector3d u = n.unitOrthogonal(), w = n.cross(u);
  // The corners' covariance in (u, w): the principal axis's angle.
  double cuu = 0, cww = 0, cuw = 0;
  for (const ClusterFace& f : faces)
    for (const Eigen::Vector3f& v : f.v) {
      const Eigen::Vector3d d = v.cast<double>() - centroid;
      const double a = d.dot(u), b = d.dot(w);
      cuu += a * a, cww += b * b, cuw += a * b;
    }
  const double angle = 0.5 * std::atan2(2 * cuw, cuu - cww);
  const Eigen::Vector3d a1 = std::cos(angle) * u + std::sin(angle) * w, a2 = n.cross(a1);
  double lo1 = std::numeric_limits<double>::infinity(), hi1 = -lo1, lo2 = lo1, hi2 = -lo1;
  for (const ClusterFace& f : faces)
    for (const Eigen::Vector3f& v : f.v) {
      const Eigen::Vector3d d = v.cast<double>() - centroid;
      lo1 = std::min(lo1, d.dot(a1)), hi1 = std::max(hi1, d.dot(a1));
      lo2 = std::min(lo2, d.dot(a2)), hi2 = std::max(hi2, d.dot(a2));
    }
  double h1 = 0.5 * (hi1 - lo1), h2 = 0.5 * (hi2 - lo2);
  const double box = 4 * h1 * h2;
  if (box > 0) {
    const double scale = std::sqrt(projected / box);
    h1 *= scale, h2 *= scale;
  } else {  // the corners on a line: a square of the area
    h1 = h2 = 0.5 * std::sqrt(projected);
  }
  const Eigen::Vector3d middle = centroid - (centroid - on).dot(n) * n;
  e->v = {middle - h1 * a1 - h2 * a2, middle + h1 * a1 - h2 * a2, middle + h1 * a1 + h2 * a2,
          middle - h1 * a1 + h2 * a2};
  e->corners = 4;
  e->normal = n;
  e->area = 4 * h1 * h2;
}

// The triangle (a, b, c) halved across its longest edge until no edge is
// longer than `piece` (a sliver gives about 2 L / piece pieces, not the
// (L / piece)^2 of a regular cut); each piece keeps the triangle's winding.
void Bisect(Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c, double piece, int polygon,
            ObjectClusters* out) {
  std::vector<std::array<Eigen::Vector3d, 3>> stack{{a, b, c}};
  while (!stack.empty()) {
    const auto t = stack.back();
    stack.pop_back();
    const double ab = (t[1] - t[0]).squaredNorm(), bc = (t[2] - t[1]).squaredNorm(),
                 ca = (t[0] - t[2]).squaredNorm();
    if (std::max({ab, bc, ca}) > piece * piece) {
      // Rotate so that the longest edge is (p, q), r opposite.
      const int k = ab >= bc && ab >= ca ? 0 : bc >= ca ? 1 : 2;
      const Eigen::Vector3d p = t[k], q = t[(k + 1) % 3], r = t[(k + 2) % 3], m = 0.5 * (p + q);
      stack.push_back({p, m, r});
      stack.push_back({m, q, r});
      continue;
    }
    ClusterFace f;
    f.v = {t[0].cast<float>(), t[1].cast<float>(), t[2].cast<float>()};
    f.area = float(0.5 * (t[1] - t[0]).cross(t[2] - t[0]).norm());
    if (!(f.area > 0)) continue;
    out->faces.push_back(f);
    out->polygon.push_back(polygon);
  }
}

// Which pieces meet at each corner (corners within 0.1 micrometre are one:
// files that repeat a position for each face meet as those that share it).
struct Corners {
  std::vector<std::array<int, 3>> of;  // per piece, its corners' ids
  std::vector<int> start, piece;       // corner c's pieces: piece[start[c]] .. piece[start[c + 1] - 1]
};

Corners MeetAt(const std::vector<ClusterFace>& faces) {
  using Key = std::array<long long, 3>;
  std::vector<std::pair<Key, int>> at;  // (corner, 3 piece + k)
  at.reserve(3 * faces.size());
  for (size_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& x = faces[f].v[k];
      at.push_back({Key{std::llround(double(x.x()) * 1e7), std::llround(double(x.y()) * 1e7),
                        std::llround(double(x.z()) * 1e7)},
                    int(3 * f + k)});
    }
  std::sort(at.begin(), at.end());
  Corners out;
  out.of.resize(faces.size());
  out.piece.reserve(at.size());
  for (size_t i = 0; i < at.size(); ++i) {
    if (i == 0 || at[i].first != at[i - 1].first) out.start.push_back(int(i));
    out.of[at[i].second / 3][at[i].second % 3] = int(out.start.size()) - 1;
    out.piece.push_back(at[i].second / 3);
  }
  out.start.push_back(int(at.size()));
  return out;
}

}  // namespace

ObjectClusters ClusterObject(const Scene& scene, const Object& object, double element_size,
                             const std::vector<uint8_t>& small) {
  ObjectClusters out;
  out.clustered.assign(object.polygons.size(), 0);
  // The pieces: each triangle of a small polygon halved until no edge is
  // longer than half the element size.
  for (const Triangle& t : object.triangles)
    if (small[t.polygon])
      Bisect(scene.positions[t.v[0]], scene.positions[t.v[1]], scene.positions[t.v[2]], element_size / 2,
             t.polygon, &out);
  const size_t n = out.faces.size();
  std::vector<Box> boxes(n);
  std::vector<Eigen::Vector3f> fronts(n), centres(n);
  for (size_t f = 0; f < n; ++f) {
    const ClusterFace& face = out.faces[f];
    for (const Eigen::Vector3f& v : face.v) boxes[f].Add(v.cast<double>());
    fronts[f] = (face.v[1] - face.v[0]).cross(face.v[2] - face.v[0]).normalized();
    centres[f] = (face.v[0] + face.v[1] + face.v[2]) / 3.0f;
  }
  const Corners corners = MeetAt(out.faces);
  const double keep = std::cos(kClusterCone), turn = std::cos(2 * kClusterCone);
  std::vector<int> owner(n, -1), seen(n, -1), corner_seen(corners.start.size(), -1);
  for (size_t seed = 0; seed < n; ++seed) {
    if (owner[seed] >= 0) continue;
    const int id = int(seed);
    std::vector<int> group{id};
    owner[seed] = seen[seed] = id;
    Box box = boxes[seed];
    // The area-weighted sum of the fronts (its length the area projected
    // onto the mean plane) and the area.
    Eigen::Vector3d sum = double(out.faces[seed].area) * fronts[seed].cast<double>();
    double area = out.faces[seed].area;
    bool several = false;  // of more than one polygon
    // Grown nearest first (a compact patch, not a breadth-first spray of
    // slivers), each corner's pieces looked at once per cluster. A neighbour
    // turned too far from the mean, one that would leave the mean plane less
    // than cos(kClusterCone) of the area, or one that would make the box too
    // large stays for another cluster.
    std::priority_queue<std::pair<float, int>, std::vector<std::pair<float, int>>, std::greater<>> next;
    auto reach = [&](int f) {
      for (int c : corners.of[f]) {
        if (corner_seen[c] == id) continue;
        corner_seen[c] = id;
        for (int i = corners.start[c]; i < corners.start[c + 1]; ++i) {
          const int g = corners.piece[i];
          if (owner[g] >= 0 || seen[g] == id) continue;
          seen[g] = id;
          next.push({(centres[g] - centres[seed]).squaredNorm(), g});
        }
      }
    };
    reach(id);
    while (!next.empty()) {
      const int f = next.top().second;
      next.pop();
      const Eigen::Vector3d front = fronts[f].cast<double>();
      const double a = out.faces[f].area;
      if (front.dot(sum) < turn * sum.norm() || (sum + a * front).norm() < keep * (area + a)) continue;
      Box grown = box;
      grown.Add(boxes[f]);
      if (grown.Diagonal() > std::sqrt(2.0) * element_size) continue;
      box = grown;
      sum += a * front;
      area += a;
      owner[f] = id;
      group.push_back(f);
      several = several || out.polygon[f] != out.polygon[seed];
      reach(f);
    }
    // One polygon's pair of pieces is its own element as well: a cluster
    // keeps several polygons, or three pieces or more of one.
    if (several || group.size() >= 3) {
      for (int f : group) out.clustered[out.polygon[f]] = 1;
      out.groups.push_back(std::move(group));
    } else {
      for (int f : group) owner[f] = -1;  // a later cluster may take them
    }
  }
  // The faces of a polygon that is partly clustered and in no cluster (no
  // owner: a group too small gave its faces back): their own elements.
  for (size_t f = 0; f < n; ++f)
    if (owner[f] < 0 && out.clustered[out.polygon[f]]) out.leftover.push_back(int(f));
  return out;
}

Element ClusterElement(int o, const ObjectClusters& clusters, size_t group) {
  Element e;
  e.object = o;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
  double area = 0;
  for (int f : clusters.groups[group]) {
    const ClusterFace& face = clusters.faces[f];
    const Eigen::Vector3d a = face.v[0].cast<double>(), b = face.v[1].cast<double>(),
                          c = face.v[2].cast<double>();
    sum += 0.5 * (b - a).cross(c - a);
    moment += face.area * (a + b + c) / 3.0;
    area += face.area;
    e.faces.push_back(face);
  }
  const Eigen::Vector3d centroid = moment / area;
  // The centroid of the face nearest the area centroid: a point on the surface.
  size_t nearest = 0;
  Eigen::Vector3d on = Eigen::Vector3d::Zero();
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < e.faces.size(); ++i) {
    const Eigen::Vector3d c = ((e.faces[i].v[0] + e.faces[i].v[1] + e.faces[i].v[2]) / 3.0f).cast<double>();
    if ((c - centroid).squaredNorm() < best) best = (c - centroid).squaredNorm(), nearest = i, on = c;
  }
  if (!(sum.norm() > 0)) {  // faces that cancel out (none can, by the growth's rule)
    e.area = 0;
    return e;
  }
  Proxy(e.faces, sum, centroid, on, &e);
  e.centroid = on;
  e.polygon = clusters.polygon[clusters.groups[group][nearest]];
  return e;
}

std::vector<Eigen::Vector3d> ClusterPoints(const std::vector<ClusterFace>& faces, int k) {
  double total = 0;
  for (const ClusterFace& f : faces) total += f.area;
  const int count = k * k;
  std::vector<Eigen::Vector3d> points;
  points.reserve(count);
  size_t f = 0;
  double before = 0;  // the area of the faces before f
  for (int s = 0; s < count; ++s) {
    const double at = (s + 0.5) / count * total;
    while (f + 1 < faces.size() && before + faces[f].area < at) before += faces[f++].area;
    // The sample's share of face f and a second coordinate from the golden
    // ratio's sequence, warped to a point of the triangle (uniform in area).
    const double r = std::sqrt(std::clamp((at - before) / faces[f].area, 0.0, 1.0));
    const double w = std::fmod(0.5 + s * 0.6180339887498949, 1.0);
    const Eigen::Vector3d v0 = faces[f].v[0].cast<double>(), v1 = faces[f].v[1].cast<double>(),
                          v2 = faces[f].v[2].cast<double>();
    points.push_back((1 - r) * v0 + r * (1 - w) * v1 + r * w * v2);
  }
  return points;
}

}  // namespace lumiere
