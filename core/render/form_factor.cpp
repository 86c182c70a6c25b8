#include "core/render/form_factor.h"

#include <cmath>

#include "core/geometry/raycaster.h"
#include "core/geometry/scene.h"

namespace lumiere {
namespace {

// Clips the polygon to {p : (p - x) . n > 0}, writing into `out`.
int ClipToHalfSpace(const Eigen::Vector3d* in, int count, const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                    Eigen::Vector3d* out) {
  constexpr double kEps = 1e-12;
  int m = 0;
  for (int i = 0; i < count; ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % count];
    const double da = (a - x).dot(n), db = (b - x).dot(n);
    if (da > kEps) out[m++] = a;
    if ((da > kEps) != (db > kEps)) {
      const double t = da / (da - db);
      out[m++] = a + t * (b - a);
    }
  }
  return m;
}

double ContourIntegral(const Eigen::Vector3d* p, int count, const Eigen::Vector3d& x,
                       const Eigen::Vector3d& n) {
  double sum = 0;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector3d a = p[k] - x;
    const Eigen::Vector3d b = p[(k + 1) % count] - x;
    const Eigen::Vector3d c = a.cross(b);
    const double cn = c.norm();
    if (cn < 1e-300) continue;
    const double theta = std::atan2(cn, a.dot(b));
    sum += theta * n.dot(c) / cn;
  }
  return std::abs(sum) / (2 * M_PI);
}

double FormFactor(const Eigen::Vector3d* polygon, int count, const Eigen::Vector3d& x,
                  const Eigen::Vector3d& n) {
  // The emitter's front must face x.
  Eigen::Vector3d front = Eigen::Vector3d::Zero();
  for (int i = 0; i < count; ++i) front += polygon[i].cross(polygon[(i + 1) % count]);
  if ((x - polygon[0]).dot(front) <= 0) return 0.0;
  Eigen::Vector3d clipped[16];
  if (count > 8) {
    std::vector<Eigen::Vector3d> big(2 * count);
    const int m = ClipToHalfSpace(polygon, count, x, n, big.data());
    return m >= 3 ? ContourIntegral(big.data(), m, x, n) : 0.0;
  }
  const int m = ClipToHalfSpace(polygon, count, x, n, clipped);
  return m >= 3 ? ContourIntegral(clipped, m, x, n) : 0.0;
}

}  // namespace

double PointToPolygonFormFactor(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                                const std::vector<Eigen::Vector3d>& polygon) {
  return FormFactor(polygon.data(), int(polygon.size()), x, n);
}

double PointToPolygonFormFactor(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                                const Eigen::Vector3d* polygon, int count) {
  return FormFactor(polygon, count, x, n);
}

std::vector<Eigen::Vector3d> TrianglePoints(const std::array<Eigen::Vector3d, 3>& t, int k) {
  std::vector<Eigen::Vector3d> points;
  const Eigen::Vector3d e1 = (t[1] - t[0]) / k, e2 = (t[2] - t[0]) / k;
  for (int i = 0; i < k; ++i)
    for (int j = 0; i + j < k; ++j) {
      const Eigen::Vector3d base = t[0] + i * e1 + j * e2;
      points.push_back(base + (e1 + e2) / 3.0);                           // upright sub-triangle
      if (i + j + 1 < k) points.push_back(base + 2.0 * (e1 + e2) / 3.0);  // inverted one
    }
  return points;
}

double PolygonToPolygonFormFactor(const std::vector<Eigen::Vector3d>& receiver,
                                  const std::vector<Eigen::Vector3d>& emitter, int n) {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < receiver.size(); ++i)
    normal += receiver[i].cross(receiver[(i + 1) % receiver.size()]);
  normal.normalize();
  double sum = 0;
  int count = 0;
  if (receiver.size() == 4) {  // a parallelogram: midpoints of an n x n grid
    const Eigen::Vector3d u = receiver[1] - receiver[0], v = receiver[3] - receiver[0];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j, ++count)
        sum += PointToPolygonFormFactor(receiver[0] + (i + 0.5) / n * u + (j + 0.5) / n * v, normal, emitter);
    return sum / count;
  }
  // Any other polygon: its triangles, each sampled with n^2 stratified points
  // and weighted by its area.
  double area = 0;
  for (const auto& t : TriangulateLoop(receiver)) {
    const std::array<Eigen::Vector3d, 3> tri = {receiver[t[0]], receiver[t[1]], receiver[t[2]]};
    const double a = 0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).norm();
    double tri_sum = 0;
    const auto points = TrianglePoints(tri, n);
    for (const auto& p : points) tri_sum += PointToPolygonFormFactor(p, normal, emitter);
    sum += a * tri_sum / points.size();
    area += a;
  }
  return area > 0 ? sum / area : 0.0;
}

double Visibility(const RayCaster& caster, const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                  const std::vector<Eigen::Vector3d>& targets, double epsilon) {
  return ShadedVisibility(&caster, x, n, n, targets, epsilon);
}

double ShadedVisibility(const RayCaster* caster, const Eigen::Vector3d& x, const Eigen::Vector3d& shading,
                        const Eigen::Vector3d& face, const std::vector<Eigen::Vector3d>& targets,
                        double epsilon) {
  int visible = 0, counted = 0;
  for (const Eigen::Vector3d& target : targets) {
    const Eigen::Vector3d d = target - x;
    if (d.dot(shading) <= 0) continue;
    ++counted;
    if (d.dot(face) <= 0) continue;
    const double length = d.norm();
    if (!caster || length <= 2 * epsilon || !caster->Occluded(x, d / length, epsilon, length - epsilon))
      ++visible;
  }
  return counted ? double(visible) / counted : 0.0;
}

double PairVisibility(const RayCaster& caster, const std::vector<Eigen::Vector3d>& origins,
                      const Eigen::Vector3d& n, const std::vector<Eigen::Vector3d>& targets, int shift,
                      double epsilon) {
  if (origins.empty() || targets.empty()) return 0.0;
  int visible = 0, counted = 0;
  for (size_t a = 0; a < origins.size(); ++a) {
    const Eigen::Vector3d& x = origins[a];
    const Eigen::Vector3d d = targets[(a + shift) % targets.size()] - x;
    if (d.dot(n) <= 0) continue;
    ++counted;
    const double length = d.norm();
    if (length <= 2 * epsilon || !caster.Occluded(x, d / length, epsilon, length - epsilon)) ++visible;
  }
  return counted ? double(visible) / counted : 0.0;
}

double UnoccludedVisibility(const Eigen::Vector3d& x, const Eigen::Vector3d& n,
                            const std::vector<Eigen::Vector3d>& targets) {
  for (const Eigen::Vector3d& target : targets)
    if ((target - x).dot(n) > 0) return 1.0;
  return 0.0;
}

double UnoccludedPairVisibility(const std::vector<Eigen::Vector3d>& origins, const Eigen::Vector3d& n,
                                const std::vector<Eigen::Vector3d>& targets, int shift) {
  if (origins.empty() || targets.empty()) return 0.0;
  for (size_t a = 0; a < origins.size(); ++a)
    if ((targets[(a + shift) % targets.size()] - origins[a]).dot(n) > 0) return 1.0;
  return 0.0;
}

}  // namespace lumiere
