#include "core/render/hemicube.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lumiere {
namespace {

constexpr uint64_t kFull = ~uint64_t(0);
constexpr double kNear = 1e-9;  // metres: the near clipping plane D >= kNear

// Boundary position k (0 to 31) of the unit cell: 8 per side at k / 8,
// counter-clockwise from (0, 0).
constexpr std::array<double, 2> BoundaryPoint(int k) {
  const int side = k / 8;
  const double f = (k % 8) / 8.0;
  switch (side) {
    case 0:
      return {f, 0.0};
    case 1:
      return {1.0, f};
    case 2:
      return {1.0 - f, 1.0};
    default:
      return {0.0, 1.0 - f};
  }
}

// The table: [entry][exit] -> sub-cells whose centres lie left of the segment
// entry -> exit (coordinates are multiples of 1/16, so the cross products are
// exact and the tie rule partitions the cell between the two directions).
constexpr std::array<std::array<uint64_t, 32>, 32> MakeEdgeTable() {
  std::array<std::array<uint64_t, 32>, 32> table{};
  for (int e = 0; e < 32; ++e)
    for (int x = 0; x < 32; ++x) {
      const auto a = BoundaryPoint(e), b = BoundaryPoint(x);
      const double dx = b[0] - a[0], dy = b[1] - a[1];
      uint64_t mask = 0;
      for (int sy = 0; sy < 8; ++sy)
        for (int sx = 0; sx < 8; ++sx) {
          const double cx = (sx + 0.5) / 8, cy = (sy + 0.5) / 8;
          const double cross = dx * (cy - a[1]) - dy * (cx - a[0]);
          const bool tie_here = cross == 0 && (dx > 0 || (dx == 0 && dy > 0));
          if (cross > 0 || tie_here) mask |= uint64_t(1) << (8 * sy + sx);
        }
      table[e][x] = mask;
    }
  return table;
}

// Built once, on first use (a constexpr table exceeds clang's constant-
// evaluation step limit: 32 x 32 x 64 cross products).
const std::array<std::array<uint64_t, 32>, 32>& EdgeTable() {
  static const std::array<std::array<uint64_t, 32>, 32> table = MakeEdgeTable();
  return table;
}

// Edge function E(X, Y) = ex X + ey Y + e0, positive on the polygon's inner
// side; (ox, oy) a point of the line and (dx, dy) its direction with the
// inside on the left.
struct Edge {
  double ex, ey, e0;
  double ox, oy, dx, dy;
};

// Edges of a projected convex polygon with the inside on the left whatever
// its orientation; false when its area is (nearly) zero.
bool MakeEdges(const Eigen::Vector2d* p, int count, Edge* edges) {
  double area2 = 0;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector2d& a = p[k];
    const Eigen::Vector2d& b = p[(k + 1) % count];
    area2 += a.x() * b.y() - a.y() * b.x();
  }
  if (!(std::abs(area2) > 1e-12)) return false;
  const double s = area2 > 0 ? 1.0 : -1.0;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector2d& a = p[k];
    const Eigen::Vector2d d = s * (p[(k + 1) % count] - a);
    // Left of d: d.x (Y - a.y) - d.y (X - a.x) > 0.
    edges[k] = {-d.y(), d.x(), d.y() * a.x() - d.x() * a.y(), a.x(), a.y(), d.x(), d.y()};
  }
  return true;
}

// The coverage mask of cell (cx, cy) (the square [cx, cx + 1] x [cy, cy + 1]).
uint64_t CellMask(const Edge* edges, int count, int cx, int cy) {
  uint64_t mask = kFull;
  for (int k = 0; k < count; ++k) {
    const Edge& e = edges[k];
    const double e00 = e.ex * cx + e.ey * cy + e.e0;
    const double e10 = e00 + e.ex, e01 = e00 + e.ey, e11 = e00 + e.ex + e.ey;
    const double lo = std::min(std::min(e00, e10), std::min(e01, e11));
    const double hi = std::max(std::max(e00, e10), std::max(e01, e11));
    if (lo >= 0) continue;  // the cell lies on the inner side
    if (hi <= 0) return 0;  // on the outer side
    // Where the line enters and leaves the cell (Liang-Barsky on the line).
    const double ox = e.ox - cx, oy = e.oy - cy;
    double t0 = -std::numeric_limits<double>::infinity(), t1 = std::numeric_limits<double>::infinity();
    if (e.dx != 0) {
      const double ta = -ox / e.dx, tb = (1 - ox) / e.dx;
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
    if (e.dy != 0) {
      const double ta = -oy / e.dy, tb = (1 - oy) / e.dy;
      t0 = std::max(t0, std::min(ta, tb));
      t1 = std::min(t1, std::max(ta, tb));
    }
    int entry = -1, exit = -1;
    if (t0 < t1) {
      entry = BoundaryPosition({ox + t0 * e.dx, oy + t0 * e.dy});
      exit = BoundaryPosition({ox + t1 * e.dx, oy + t1 * e.dy});
    }
    if (entry == exit) {
      // The line cuts a corner by less than the positions resolve: the cell
      // goes with its centre.
      if (e00 + 0.5 * (e.ex + e.ey) < 0) return 0;
      continue;
    }
    mask &= EdgeTable()[entry][exit];
    if (!mask) return 0;
  }
  return mask;
}

// Face f of the hemicube: face coordinates (P, Q, D) = (pa . L, qa . L, da . L)
// of a point L in the frame (u, v, n); the face is D = 1, P in [-1, 1], Q in
// [-1, 1] (top) or [0, 1] (sides).
struct Face {
  Eigen::Vector3d pa, qa, da;
  bool top;
};
const std::array<Face, 5>& Faces() {
  static const std::array<Face, 5> faces = {
      Face{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, true}, Face{{0, 1, 0}, {0, 0, 1}, {1, 0, 0}, false},
      Face{{0, -1, 0}, {0, 0, 1}, {-1, 0, 0}, false}, Face{{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}, false},
      Face{{1, 0, 0}, {0, 0, 1}, {0, -1, 0}, false}};
  return faces;
}

// Sutherland-Hodgman against the plane a . (P, Q, D) >= offset.
int ClipPlane(const Eigen::Vector3d* in, int count, const Eigen::Vector3d& a, double offset,
              Eigen::Vector3d* out) {
  int m = 0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d& p = in[i];
    const Eigen::Vector3d& q = in[(i + 1) % count];
    const double dp = a.dot(p) - offset, dq = a.dot(q) - offset;
    if (dp >= 0) out[m++] = p;
    if ((dp >= 0) != (dq >= 0)) out[m++] = p + dp / (dp - dq) * (q - p);
  }
  return m;
}

}  // namespace

uint64_t EdgeMask(int entry, int exit) {
  if (entry < 0 || entry > 31 || exit < 0 || exit > 31)
    throw std::out_of_range("edge table positions must be 0 to 31, got " + std::to_string(entry) + ", " +
                            std::to_string(exit));
  return EdgeTable()[entry][exit];
}

int BoundaryPosition(const Eigen::Vector2d& p) {
  const double bottom = std::abs(p.y()), right = std::abs(1 - p.x()), top = std::abs(1 - p.y()),
               left = std::abs(p.x());
  const double nearest = std::min(std::min(bottom, right), std::min(top, left));
  double param;
  if (nearest == bottom)
    param = p.x();
  else if (nearest == right)
    param = 1 + p.y();
  else if (nearest == top)
    param = 2 + (1 - p.x());
  else
    param = 3 + (1 - p.y());
  return int(std::lround(std::clamp(param, 0.0, 4.0) * 8)) & 31;
}

uint64_t CoverageMask(const Eigen::Vector2d* polygon, int count) {
  if (count < 3 || count > 16)
    throw std::invalid_argument("coverage mask: polygon must have 3 to 16 corners");
  Edge edges[16];
  if (!MakeEdges(polygon, count, edges)) return 0;
  return CellMask(edges, count, 0, 0);
}

Hemicube::Hemicube(int cells, HemicubeBuffer buffer) : cells_(cells), buffer_(buffer) {
  if (cells < 2 || cells > 4096 || cells % 2)
    throw std::invalid_argument("hemicube cells must be even, 2 to 4096, got " + std::to_string(cells));
  const int r = cells, h = cells / 2;
  const double step = 2.0 / r, area = step * step;
  delta_.resize(size_t(r) * r + 4 * size_t(r) * h);
  for (int y = 0; y < r; ++y)
    for (int x = 0; x < r; ++x) {
      const double a = -1 + (x + 0.5) * step, b = -1 + (y + 0.5) * step;
      const double s = a * a + b * b + 1;
      delta_[size_t(y) * r + x] = area / (M_PI * s * s);
    }
  for (int f = 0; f < 4; ++f)
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < r; ++x) {
        const double a = -1 + (x + 0.5) * step, z = (y + 0.5) * step;
        const double s = a * a + z * z + 1;
        delta_[size_t(r) * r + size_t(f) * r * h + size_t(y) * r + x] = z * area / (M_PI * s * s);
      }
  if (buffer_ == HemicubeBuffer::kZBuffer) {
    depth_.assign(delta_.size(), 0.0f);
    id_.assign(delta_.size(), -1);
  } else {
    fragments_.resize(delta_.size());
  }
}

double Hemicube::DeltaSum() const {
  double sum = 0;
  for (double d : delta_) sum += d;
  return sum;
}

void Hemicube::Accumulate(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                          const std::vector<HemicubePolygon>& polygons, double weight, double* row,
                          int skip) {
  // The frame (u, v, n).
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d v = n.cross(a).normalized();
  const Eigen::Vector3d u = v.cross(n);
  Eigen::Vector3d local[8];
  for (const HemicubePolygon& polygon : polygons) {
    if (polygon.id == skip && skip >= 0) continue;
    if (polygon.corners < 3 || polygon.corners > 8)
      throw std::invalid_argument("hemicube polygons must have 3 to 8 corners, got " +
                                  std::to_string(polygon.corners));
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (int k = 0; k < polygon.corners; ++k) {
      const Eigen::Vector3d d = polygon.v[k] - x;
      local[k] = {d.dot(u), d.dot(v), d.dot(n)};
    }
    for (int k = 0; k < polygon.corners; ++k) normal += local[k].cross(local[(k + 1) % polygon.corners]);
    // Plane normal . L = c; c < 0 when the front faces x.
    const double c = normal.dot(local[0]);
    const double scale = normal.norm() * local[0].norm();
    if (!(std::abs(c) > 1e-12 * scale)) continue;  // the plane passes through x
    Project(local, polygon.corners, c < 0 ? polygon.id : -1, normal, c);
  }
  const double weight_64 = weight / 64.0;
  if (buffer_ == HemicubeBuffer::kZBuffer) {
    for (size_t cell = 0; cell < delta_.size(); ++cell) {
      if (id_[cell] >= 0) row[id_[cell]] += weight * delta_[cell];
      id_[cell] = -1;
      depth_[cell] = 0.0f;
    }
    return;
  }
  for (int cell : touched_) {
    uint64_t seen = 0;
    for (const Fragment& f : fragments_[cell]) {
      const uint64_t visible = f.mask & ~seen;
      if (f.id >= 0 && visible) row[f.id] += weight_64 * delta_[cell] * std::popcount(visible);
      seen |= f.mask;
    }
    fragments_[cell].clear();
  }
  touched_.clear();
}

void Hemicube::Project(const Eigen::Vector3d* local, int corners, int id, const Eigen::Vector3d& normal,
                       double c) {
  const int r = cells_;
  const double half = 0.5 * r;
  Eigen::Vector3d buffer_a[16], buffer_b[16];
  Eigen::Vector2d projected[16];
  for (int f = 0; f < 5; ++f) {
    const Face& face = Faces()[f];
    int m = corners;
    bool any_front = false;
    for (int k = 0; k < corners; ++k) {
      buffer_a[k] = {face.pa.dot(local[k]), face.qa.dot(local[k]), face.da.dot(local[k])};
      any_front |= buffer_a[k].z() > kNear;
    }
    if (!any_front) continue;
    // The face's frustum: D - P, D + P, D - Q >= 0, D + Q >= 0 (top) or
    // Q >= 0 (sides), D >= near.
    m = ClipPlane(buffer_a, m, {-1, 0, 1}, 0, buffer_b);
    if (m < 3) continue;
    m = ClipPlane(buffer_b, m, {1, 0, 1}, 0, buffer_a);
    if (m < 3) continue;
    m = ClipPlane(buffer_a, m, {0, -1, 1}, 0, buffer_b);
    if (m < 3) continue;
    m = ClipPlane(buffer_b, m, face.top ? Eigen::Vector3d(0, 1, 1) : Eigen::Vector3d(0, 1, 0), 0, buffer_a);
    if (m < 3) continue;
    m = ClipPlane(buffer_a, m, {0, 0, 1}, kNear, buffer_b);
    if (m < 3) continue;
    // Cell coordinates: X = (P / D + 1) R / 2, Y = (Q / D + 1) R / 2 (top)
    // or Q / D x R / 2 (sides).
    // Clipping leaves (nearly) repeated corners; an edge between two of
    // them has a direction set by rounding, and its line would cut the
    // polygon wrongly: corners closer than 1e-6 cell are merged.
    int kept = 0;
    for (int k = 0; k < m; ++k) {
      const double inv = 1.0 / buffer_b[k].z();
      const Eigen::Vector2d q((buffer_b[k].x() * inv + 1) * half,
                              (buffer_b[k].y() * inv + (face.top ? 1 : 0)) * half);
      if (kept == 0 || (q - projected[kept - 1]).squaredNorm() > 1e-12) projected[kept++] = q;
    }
    while (kept > 1 && (projected[kept - 1] - projected[0]).squaredNorm() <= 1e-12) --kept;
    m = kept;
    if (m < 3) continue;
    // Inverse distance along the cell direction (p, q, 1) in face
    // coordinates: w = normal . (p pa + q qa + da) / c, linear in (X, Y).
    const double np = normal.dot(face.pa), nq = normal.dot(face.qa), nd = normal.dot(face.da);
    const double step = 2.0 / r;
    const Eigen::Vector3d w_gradient(np * step / c, nq * step / c, (nd - np - (face.top ? nq : 0.0)) / c);
    Rasterise(f, projected, m, id, w_gradient);
  }
}

void Hemicube::Rasterise(int face, const Eigen::Vector2d* p, int count, int id,
                         const Eigen::Vector3d& w_gradient) {
  Edge edges[16];
  if (!MakeEdges(p, count, edges)) return;
  const int r = cells_, height = face == 0 ? r : r / 2;
  const size_t offset = face == 0 ? 0 : size_t(r) * r + size_t(face - 1) * r * (r / 2);
  double min_x = p[0].x(), max_x = p[0].x(), min_y = p[0].y(), max_y = p[0].y();
  for (int k = 1; k < count; ++k) {
    min_x = std::min(min_x, p[k].x()), max_x = std::max(max_x, p[k].x());
    min_y = std::min(min_y, p[k].y()), max_y = std::max(max_y, p[k].y());
  }
  const int x0 = std::max(0, int(std::floor(min_x))), x1 = std::min(r - 1, int(std::ceil(max_x)) - 1);
  const int y0 = std::max(0, int(std::floor(min_y))), y1 = std::min(height - 1, int(std::ceil(max_y)) - 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const size_t cell = offset + size_t(y) * r + x;
      if (buffer_ == HemicubeBuffer::kZBuffer) {
        const double cx = x + 0.5, cy = y + 0.5;
        bool inside = true;
        for (int k = 0; k < count && inside; ++k)
          inside = edges[k].ex * cx + edges[k].ey * cy + edges[k].e0 >= 0;
        if (!inside) continue;
        const float w = float(w_gradient.x() * cx + w_gradient.y() * cy + w_gradient.z());
        if (w > depth_[cell]) depth_[cell] = w, id_[cell] = id;
        continue;
      }
      const uint64_t mask = CellMask(edges, count, x, y);
      if (!mask) continue;
      const double cx = std::clamp(x + 0.5, min_x, max_x), cy = std::clamp(y + 0.5, min_y, max_y);
      Insert(int(cell), {float(w_gradient.x() * cx + w_gradient.y() * cy + w_gradient.z()), id, mask});
    }
}

void Hemicube::Insert(int cell, const Fragment& fragment) {
  std::vector<Fragment>& list = fragments_[cell];
  if (list.empty()) touched_.push_back(cell);
  uint64_t nearer = 0;
  size_t position = 0;
  while (position < list.size() && list[position].depth >= fragment.depth) nearer |= list[position++].mask;
  if (!(fragment.mask & ~nearer)) return;  // fully hidden by nearer fragments: destroyed
  list.insert(list.begin() + position, fragment);
  // Fragments behind that are now fully hidden are destroyed (all of them
  // once the cover is full, as behind an inserted full fragment).
  uint64_t cover = nearer | fragment.mask;
  size_t kept = position + 1;
  for (size_t k = position + 1; k < list.size(); ++k) {
    if (!(list[k].mask & ~cover)) continue;
    cover |= list[k].mask;
    list[kept++] = list[k];
  }
  list.resize(kept);
}

}  // namespace lumiere
