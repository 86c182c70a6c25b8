#include "core/geometry/surfaces.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <unordered_map>

namespace lumiere {
namespace {

// One vertex id per position: vertices at one point (to 1e-9 of the scene's
// extent) are one vertex, whatever their indices in the file.
std::vector<int> WeldedIds(const Scene& scene, const Eigen::AlignedBox3d& bounds) {
  const double cell = std::max(bounds.sizes().maxCoeff(), 1e-30) * 1e-9;
  struct Hash {
    size_t operator()(const std::array<long long, 3>& k) const {
      return size_t(k[0] * 73856093LL ^ k[1] * 19349663LL ^ k[2] * 83492791LL);
    }
  };
  std::unordered_map<std::array<long long, 3>, int, Hash> ids;
  std::vector<int> out(scene.positions.size());
  for (size_t i = 0; i < scene.positions.size(); ++i) {
    // Vertices no face uses may lie outside the bounds: clamped, they key
    // within range (and no edge reads them).
    const Eigen::Vector3d p =
        (scene.positions[i].cwiseMax(bounds.min()).cwiseMin(bounds.max()) - bounds.min());
    const std::array<long long, 3> key{std::llround(p.x() / cell), std::llround(p.y() / cell),
                                       std::llround(p.z() / cell)};
    out[i] = ids.emplace(key, int(ids.size())).first->second;
  }
  return out;
}

uint64_t EdgeKey(int a, int b) { return uint64_t(uint32_t(std::min(a, b))) << 32 | uint32_t(std::max(a, b)); }
uint64_t DirectedKey(int a, int b) { return uint64_t(uint32_t(a)) << 32 | uint32_t(b); }

// The faces of one object that use each undirected edge, with the direction
// each runs it in.
struct EdgeUse {
  int polygon;
  int corner;    // the edge runs from this corner of the polygon's loop to the next
  bool forward;  // from the smaller welded id to the larger
};

std::unordered_map<uint64_t, std::vector<EdgeUse>> EdgeUses(const Object& object,
                                                            const std::vector<int>& id) {
  std::unordered_map<uint64_t, std::vector<EdgeUse>> uses;
  for (size_t p = 0; p < object.polygons.size(); ++p) {
    const std::vector<int>& loop = object.polygons[p].position;
    for (size_t k = 0; k < loop.size(); ++k) {
      const int a = id[loop[k]], b = id[loop[(k + 1) % loop.size()]];
      if (a != b) uses[EdgeKey(a, b)].push_back({int(p), int(k), a < b});
    }
  }
  return uses;
}

void Turn(Polygon* p) {
  std::reverse(p->position.begin(), p->position.end());
  std::reverse(p->texcoord.begin(), p->texcoord.end());
  std::reverse(p->normal.begin(), p->normal.end());
  p->front = -p->front;
}

// Six times the volume the triangles enclose (positive when they face out).
double SignedVolume6(const Scene& scene, const Object& object, const std::vector<int>& polygons,
                     const std::vector<char>& turn) {
  std::vector<char> in(object.polygons.size(), 0);
  for (int p : polygons) in[p] = 1;
  double v = 0;
  for (const Triangle& t : object.triangles) {
    if (!in[t.polygon]) continue;
    const Eigen::Vector3d &a = scene.positions[t.v[0]], &b = scene.positions[t.v[1]],
                          &c = scene.positions[t.v[2]];
    v += (turn[t.polygon] ? -1.0 : 1.0) * a.dot(b.cross(c));
  }
  return v;
}

// One connected surface: its faces, whether every edge has two faces, and
// whether it could be wound consistently.
struct Surface {
  std::vector<int> polygons;
  bool closed = true;
  bool orientable = true;
};

// Connected surfaces of `object`, with `turn` set so that each is consistent
// (from its largest face).
std::vector<Surface> ConsistentSurfaces(const Object& object, const std::vector<int>& id,
                                        std::vector<char>* turn) {
  const size_t n = object.polygons.size();
  struct Link {
    int to;
    bool same_direction;
  };
  std::vector<std::vector<Link>> links(n);
  std::vector<char> open(n, 0);
  for (const auto& [key, uses] : EdgeUses(object, id)) {
    if (uses.size() == 2 && uses[0].polygon != uses[1].polygon) {
      const bool same = uses[0].forward == uses[1].forward;
      links[uses[0].polygon].push_back({uses[1].polygon, same});
      links[uses[1].polygon].push_back({uses[0].polygon, same});
    } else {
      for (const EdgeUse& u : uses) open[u.polygon] = 1;
    }
  }
  std::vector<int> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = int(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return object.polygons[a].area > object.polygons[b].area; });
  turn->assign(n, 0);
  std::vector<char> seen(n, 0);
  std::vector<Surface> surfaces;
  for (int seed : order) {
    if (seen[seed]) continue;
    Surface s;
    std::deque<int> queue{seed};
    seen[seed] = 1;
    while (!queue.empty()) {
      const int p = queue.front();
      queue.pop_front();
      s.polygons.push_back(p);
      if (open[p]) s.closed = false;
      for (const Link& l : links[p]) {
        // Consistent neighbours run their shared edge in opposite directions.
        const char wanted = char((*turn)[p] ^ (l.same_direction ? 1 : 0));
        if (!seen[l.to]) {
          seen[l.to] = 1;
          (*turn)[l.to] = wanted;
          queue.push_back(l.to);
        } else if ((*turn)[l.to] != wanted) {
          s.orientable = false;
        }
      }
    }
    surfaces.push_back(std::move(s));
  }
  return surfaces;
}

}  // namespace

std::vector<OrientationRepair> RepairOrientation(Scene* scene) {
  const Eigen::AlignedBox3d bounds = scene->Bounds();
  const double extent = bounds.sizes().maxCoeff();
  const std::vector<int> id = WeldedIds(*scene, bounds);
  std::vector<OrientationRepair> repairs;
  for (size_t o = 0; o < scene->objects.size(); ++o) {
    Object& object = scene->objects[o];
    std::vector<char> turn;
    std::vector<Surface> surfaces = ConsistentSurfaces(object, id, &turn);
    OrientationRepair repair;
    repair.object = int(o);
    for (Surface& s : surfaces) {
      if (!s.orientable) {  // no consistent winding exists: leave it as written
        for (int p : s.polygons) turn[p] = 0;
        continue;
      }
      bool invert;  // the other of the two consistent windings
      std::string rule;
      if (s.closed) {
        Eigen::AlignedBox3d box;
        for (int p : s.polygons)
          for (int i : object.polygons[p].position) box.extend(scene->positions[i]);
        const bool shell = (box.min() - bounds.min()).cwiseAbs().maxCoeff() <= 1e-6 * extent &&
                           (box.max() - bounds.max()).cwiseAbs().maxCoeff() <= 1e-6 * extent;
        const double volume = SignedVolume6(*scene, object, s.polygons, turn);
        invert = shell ? volume > 0 : volume < 0;
        rule = shell ? "into the room: the surface is closed and holds the scene"
                     : "outward: the surface is closed";
      } else {
        double kept = 0, turned = 0;
        for (int p : s.polygons) (turn[p] ? turned : kept) += object.polygons[p].area;
        invert = turned > kept;
        rule = "to agree with their neighbours";
      }
      for (int p : s.polygons) {
        if (invert) turn[p] = char(!turn[p]);
        if (turn[p] && (repair.rule.empty() || rule != "to agree with their neighbours")) repair.rule = rule;
      }
    }
    for (size_t p = 0; p < object.polygons.size(); ++p)
      if (turn[p]) Turn(&object.polygons[p]), repair.lines.push_back(object.polygons[p].line);
    if (repair.lines.empty()) continue;
    for (Triangle& t : object.triangles)
      if (turn[t.polygon]) std::swap(t.v[1], t.v[2]);
    std::sort(repair.lines.begin(), repair.lines.end());
    object.turned_lines = repair.lines;
    repairs.push_back(std::move(repair));
  }
  return repairs;
}

namespace {

struct Corner {
  int position, texcoord;
};

// The texture coordinate of a corner (NaN for none), for comparing two faces'.
Eigen::Vector2d Uv(const Scene& scene, int texcoord) {
  return texcoord < 0 ? Eigen::Vector2d::Constant(std::nan("")) : scene.texcoords[texcoord];
}

bool SameUv(const Scene& scene, int a, int b) {
  if (a < 0 || b < 0) return a < 0 && b < 0;
  return (scene.texcoords[a] - scene.texcoords[b]).cwiseAbs().maxCoeff() <= 1e-9;
}

// The outline of a region of faces as one loop of corners, or empty where it
// has none (a hole, a vertex touching itself, an inconsistent winding).
std::vector<Corner> Outline(const Object& object, const std::vector<int>& region,
                            const std::vector<int>& id) {
  std::unordered_map<uint64_t, int> directed;  // edge -> count
  for (int p : region) {
    const std::vector<int>& loop = object.polygons[p].position;
    for (size_t k = 0; k < loop.size(); ++k)
      ++directed[DirectedKey(id[loop[k]], id[loop[(k + 1) % loop.size()]])];
  }
  std::unordered_map<int, std::pair<Corner, int>> next;  // boundary: start vertex -> (its corner, end vertex)
  size_t boundary = 0;
  for (int p : region) {
    const Polygon& poly = object.polygons[p];
    const size_t n = poly.position.size();
    for (size_t k = 0; k < n; ++k) {
      const int a = id[poly.position[k]], b = id[poly.position[(k + 1) % n]];
      if (directed[DirectedKey(a, b)] != 1) return {};
      if (directed.count(DirectedKey(b, a))) continue;  // inside the region
      if (!next.emplace(a, std::make_pair(Corner{poly.position[k], poly.texcoord[k]}, b)).second)
        return {};  // two boundary edges leave one vertex
      ++boundary;
    }
  }
  if (boundary < 3) return {};
  std::vector<Corner> loop;
  int v = next.begin()->first;
  for (size_t steps = 0; steps < boundary; ++steps) {
    const auto it = next.find(v);
    if (it == next.end()) return {};
    loop.push_back(it->second.first);
    v = it->second.second;
    if (v == next.begin()->first && steps + 1 < boundary) return {};  // more than one loop
  }
  return v == next.begin()->first ? loop : std::vector<Corner>{};
}

// Drops corners on the straight line between their neighbours (and whose
// texture coordinate is on the line between theirs).
std::vector<Corner> WithoutStraightCorners(const Scene& scene, std::vector<Corner> loop, double tolerance) {
  bool changed = true;
  while (changed && loop.size() > 3) {
    changed = false;
    for (size_t k = 0; k < loop.size() && loop.size() > 3; ++k) {
      const Corner& a = loop[(k + loop.size() - 1) % loop.size()];
      const Corner& b = loop[k];
      const Corner& c = loop[(k + 1) % loop.size()];
      const Eigen::Vector3d pa = scene.positions[a.position], pb = scene.positions[b.position],
                            pc = scene.positions[c.position];
      const Eigen::Vector3d ac = pc - pa;
      const double t = ac.squaredNorm() > 0 ? (pb - pa).dot(ac) / ac.squaredNorm() : -1;
      if (!(t > 0 && t < 1) || (pa + t * ac - pb).norm() > tolerance) continue;
      if (b.texcoord >= 0 || a.texcoord >= 0 || c.texcoord >= 0) {
        if (a.texcoord < 0 || b.texcoord < 0 || c.texcoord < 0) continue;
        const Eigen::Vector2d ua = Uv(scene, a.texcoord), uc = Uv(scene, c.texcoord);
        if ((ua + t * (uc - ua) - Uv(scene, b.texcoord)).norm() > 1e-6) continue;
      }
      loop.erase(loop.begin() + long(k));
      changed = true;
    }
  }
  return loop;
}

// The plane a region keeps to. Exact: the seed's own, faces within
// kCoplanarAngle and `distance` of it. Near (`near`): the plane of the
// faces taken so far (their area-weighted mean normal and centre), faces within
// kNearPlanarAngle and kNearPlanarDistance of it.
struct RegionPlane {
  Eigen::Vector3d weighted_normal = Eigen::Vector3d::Zero(), weighted_centre = Eigen::Vector3d::Zero();
  double area = 0;
  void Add(const Scene& scene, const Polygon& q) {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (int i : q.position) centre += scene.positions[i];
    weighted_normal += q.area * q.front, weighted_centre += q.area * centre / double(q.position.size());
    area += q.area;
  }
  Eigen::Vector3d Normal() const { return weighted_normal.normalized(); }
  double Offset() const { return Normal().dot(weighted_centre / area); }
};

// Faces of `object` grown from `seed` across shared edges while they keep to
// its plane (RegionPlane) and material and their texture coordinates agree.
std::vector<int> Region(const Scene& scene, const Object& object, int seed,
                        const std::unordered_map<uint64_t, std::vector<EdgeUse>>& uses,
                        const std::vector<int>& id, double distance, bool near,
                        const std::vector<char>& tried, std::vector<char>* taken) {
  const Polygon& s = object.polygons[seed];
  RegionPlane plane;
  plane.Add(scene, s);
  const double cos_angle = std::cos(near ? kNearPlanarAngle : kCoplanarAngle);
  const double limit = near ? kNearPlanarDistance : distance;
  auto fits = [&](const Polygon& q) {
    const Eigen::Vector3d n = near ? plane.Normal() : s.front;
    const double offset = near ? plane.Offset() : n.dot(scene.positions[s.position[0]]);
    if (!q.planar || q.material != s.material || q.front.dot(n) < cos_angle) return false;
    for (int i : q.position)
      if (std::abs(n.dot(scene.positions[i]) - offset) > limit) return false;
    return true;
  };
  std::vector<int> region{seed};
  (*taken)[seed] = 1;
  if (!s.planar) return region;  // no plane to keep to
  for (size_t r = 0; r < region.size(); ++r) {
    const Polygon& p = object.polygons[region[r]];
    for (size_t k = 0; k < p.position.size(); ++k) {
      const size_t k1 = (k + 1) % p.position.size();
      const int a = id[p.position[k]], b = id[p.position[k1]];
      const auto it = a == b ? uses.end() : uses.find(EdgeKey(a, b));
      if (it == uses.end() || it->second.size() != 2) continue;
      for (const EdgeUse& u : it->second) {
        const Polygon& q = object.polygons[u.polygon];
        if ((*taken)[u.polygon] || (near && tried[u.polygon]) || u.forward == (a < b) || !fits(q)) continue;
        // The neighbour runs the edge from b to a: its corner u.corner is b.
        const size_t j1 = (u.corner + 1) % q.position.size();
        if (!SameUv(scene, q.texcoord[u.corner], p.texcoord[k1]) ||
            !SameUv(scene, q.texcoord[j1], p.texcoord[k]))
          continue;
        (*taken)[u.polygon] = 1;
        region.push_back(u.polygon);
        plane.Add(scene, q);
      }
    }
  }
  return region;
}

// The largest distance of a region's vertices from the plane (n, offset).
double LargestDistance(const Scene& scene, const Object& object, const std::vector<int>& region,
                       const Eigen::Vector3d& n, double offset) {
  double largest = 0;
  for (int p : region)
    for (int i : object.polygons[p].position)
      largest = std::max(largest, std::abs(n.dot(scene.positions[i]) - offset));
  return largest;
}

// The region as one polygon with its triangles, or false where it cannot be.
// Near-planar (`near`): the plane is the outline's own (Newell's normal, the
// corners' mean), every vertex of the region within kNearPlanarDistance of
// it, and the outline's corners projected onto it, in `points`.
bool MergedPolygon(const Scene& scene, const Object& object, const std::vector<int>& region,
                   const std::vector<int>& id, bool near, double tolerance, Polygon* merged,
                   std::vector<std::array<int, 3>>* triangles, std::vector<Eigen::Vector3d>* outline) {
  std::vector<Corner> loop = WithoutStraightCorners(scene, Outline(object, region, id), tolerance);
  if (loop.size() < 3) return false;
  // From the first face's first corner where the outline has it: a polygon
  // cut into a fan of triangles comes back as it was written.
  const int start = id[object.polygons[region[0]].position[0]];
  const auto first =
      std::find_if(loop.begin(), loop.end(), [&](const Corner& c) { return id[c.position] == start; });
  if (first != loop.end()) std::rotate(loop.begin(), first, loop.end());
  std::vector<Eigen::Vector3d>& points = *outline;
  points.clear();
  for (const Corner& c : loop) points.push_back(scene.positions[c.position]);
  Eigen::Vector3d front = object.polygons[region[0]].front;
  if (near) {
    Eigen::Vector3d newell = Eigen::Vector3d::Zero(), centre = Eigen::Vector3d::Zero();
    for (size_t k = 0; k < points.size(); ++k)
      newell += points[k].cross(points[(k + 1) % points.size()]), centre += points[k];
    if (!(newell.norm() > 0)) return false;
    front = newell.normalized();
    const double offset = front.dot(centre) / double(points.size());
    if (LargestDistance(scene, object, region, front, offset) > kNearPlanarDistance) return false;
    for (Eigen::Vector3d& x : points) x -= (front.dot(x) - offset) * front;
  }
  if (points.size() > kMaxConcaveVertices && !IsConvexLoop(points)) return false;
  // The faces' areas as the outline's plane sees them (a near-planar
  // region's faces tilt by up to kNearPlanarAngle).
  double area = 0;
  for (int p : region) area += object.polygons[p].area * std::abs(object.polygons[p].front.dot(front));
  *triangles = TriangulateLoop(points);
  double merged_area = 0;
  for (const auto& t : *triangles)
    merged_area += 0.5 * (points[t[1]] - points[t[0]]).cross(points[t[2]] - points[t[0]]).norm();
  if (std::abs(merged_area - area) > 1e-6 * area) return false;  // the outline crosses itself
  *merged = object.polygons[region[0]];
  merged->position.clear(), merged->texcoord.clear(), merged->normal.clear();
  // A merged polygon is flat: its corners keep no normal of their own.
  for (const Corner& c : loop)
    merged->position.push_back(c.position), merged->texcoord.push_back(c.texcoord),
        merged->normal.push_back(-1);
  for (int p : region) merged->line = std::min(merged->line, object.polygons[p].line);
  merged->area = merged_area;
  merged->front = front;
  return true;
}

}  // namespace

CoplanarMerge MergeCoplanar(Scene* scene) {
  CoplanarMerge stats;
  // Shading keeps the faces as read (their corner normals), merged or not.
  if (scene->shading_faces.empty()) scene->shading_faces = CornerNormalFaces(*scene);
  const Eigen::AlignedBox3d bounds = scene->Bounds();
  const double extent = bounds.sizes().maxCoeff();
  const std::vector<int> id = WeldedIds(*scene, bounds);
  const double distance = kCoplanarDistance * extent;
  for (Object& object : scene->objects) {
    stats.polygons_before += object.polygons.size();
    stats.triangles_before += object.triangles.size();
    const auto uses = EdgeUses(object, id);
    std::vector<std::vector<int>> triangles_of(object.polygons.size());
    for (size_t t = 0; t < object.triangles.size(); ++t)
      triangles_of[object.triangles[t].polygon].push_back(int(t));
    std::vector<char> taken(object.polygons.size(), 0);
    // Faces of a near-planar region that could not be one polygon: never
    // tried near-planar again (else every face of a large wall with a hole
    // would grow the same region once more: quadratic time).
    std::vector<char> tried(object.polygons.size(), 0);
    std::vector<Polygon> polygons;
    std::vector<Triangle> triangles;
    for (size_t seed = 0; seed < object.polygons.size(); ++seed) {
      if (taken[seed]) continue;
      Polygon merged;
      std::vector<std::array<int, 3>> loop_triangles;
      std::vector<Eigen::Vector3d> outline;
      // Near-planar first; where that region is not one polygon within
      // kNearPlanarDistance of its plane, the exactly coplanar one.
      std::vector<int> region =
          Region(*scene, object, int(seed), uses, id, distance, !tried[seed], tried, &taken);
      bool done = false, flattened = false;
      if (region.size() > 1) {
        const Polygon& s = object.polygons[seed];
        const bool exact = LargestDistance(*scene, object, region, s.front,
                                           s.front.dot(scene->positions[s.position[0]])) <= distance;
        done = MergedPolygon(*scene, object, region, id, !exact, exact ? distance : kNearPlanarDistance,
                             &merged, &loop_triangles, &outline);
        flattened = done && !exact;
        if (!done && !exact) {
          for (int p : region) taken[p] = 0, tried[p] = 1;
          region = Region(*scene, object, int(seed), uses, id, distance, false, tried, &taken);
          done = region.size() > 1 && MergedPolygon(*scene, object, region, id, false, distance, &merged,
                                                    &loop_triangles, &outline);
        }
      }
      if (done) {
        if (flattened) {  // the corners that moved become positions of their own
          ++stats.flattened_polygons;
          for (size_t k = 0; k < outline.size(); ++k) {
            const double moved = (outline[k] - scene->positions[merged.position[k]]).norm();
            if (moved <= distance) continue;
            stats.largest_move = std::max(stats.largest_move, moved);
            merged.position[k] = int(scene->positions.size());
            scene->positions.push_back(outline[k]);
          }
        }
        for (const auto& t : loop_triangles)
          triangles.push_back(
              {{merged.position[t[0]], merged.position[t[1]], merged.position[t[2]]}, int(polygons.size())});
        polygons.push_back(std::move(merged));
        continue;
      }
      for (int p : region) {  // as they were
        for (int t : triangles_of[p]) triangles.push_back({object.triangles[t].v, int(polygons.size())});
        polygons.push_back(object.polygons[p]);
      }
    }
    object.polygons = std::move(polygons);
    object.triangles = std::move(triangles);
    stats.polygons_after += object.polygons.size();
    stats.triangles_after += object.triangles.size();
  }
  return stats;
}

}  // namespace lumiere
