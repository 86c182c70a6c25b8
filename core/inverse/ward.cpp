#include "core/inverse/ward.h"

#include <algorithm>

namespace lumiere {

namespace {

// The half-vector density D(h) cos(theta_h) per unit solid angle of h
// (Walter 2005, eq. 5 times cos): exp(-tan^2 (cos^2 phi / ax^2 + sin^2 phi / ay^2))
// / (pi ax ay cos^3 theta_h).
double HalfVectorPdf(const Eigen::Vector3d& h, double ax, double ay) {
  if (h.z() <= 0) return 0;
  const double c2 = h.z() * h.z();
  const double e = (h.x() * h.x() / (ax * ax) + h.y() * h.y() / (ay * ay)) / c2;
  return std::exp(-e) / (M_PI * ax * ay * c2 * h.z());
}

}  // namespace

WardSample SampleWard(const Eigen::Vector3d& v, double ax, double ay, double u1, double u2) {
  WardSample s;
  // phi_h = atan(ay / ax tan(2 pi u2)), in the quadrant of 2 pi u2.
  const double t = 2 * M_PI * u2;
  const double phi = std::atan2(ay * std::sin(t), ax * std::cos(t));
  const double cp = std::cos(phi), sp = std::sin(phi);
  const double tan2 = -std::log(std::max(1.0 - u1, 1e-300)) / (cp * cp / (ax * ax) + sp * sp / (ay * ay));
  const double cos_h = 1 / std::sqrt(1 + tan2), sin_h = std::sqrt(tan2) * cos_h;
  const Eigen::Vector3d h(sin_h * cp, sin_h * sp, cos_h);
  const double vh = v.dot(h);
  s.l = 2 * vh * h - v;
  if (vh <= 0 || s.l.z() <= 0) return s;
  s.pdf = HalfVectorPdf(h, ax, ay) / (4 * vh);
  // f_s = D(h) / (4 (v.h)^2) with h the unit half vector (h.h = 4 (v.h)^2
  // for the unnormalised one), so f_s cos / pdf = cos_l / ((v.h) cos_h).
  s.weight = s.l.z() / (vh * cos_h);
  return s;
}

double WardPdf(const Eigen::Vector3d& l, const Eigen::Vector3d& v, double ax, double ay) {
  const Eigen::Vector3d sum = l + v;
  const double norm = sum.norm();
  if (norm <= 0) return 0;
  const Eigen::Vector3d h = sum / norm;
  const double vh = v.dot(h);
  return vh > 0 ? HalfVectorPdf(h, ax, ay) / (4 * vh) : 0.0;
}

double WardAlbedo(const Eigen::Vector3d& v, double ax, double ay, int n) {
  double sum = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) sum += SampleWard(v, ax, ay, (i + 0.5) / n, (j + 0.5) / n).weight;
  return sum / (double(n) * n);
}

WardFrame::WardFrame(const Eigen::Vector3d& n, const Eigen::Vector3d& x) {
  const Eigen::Vector3d z = n.normalized();
  Eigen::Vector3d t = x - x.dot(z) * z;
  if (t.norm() < 1e-9) t = z.unitOrthogonal();
  t.normalize();
  local_from_world.row(0) = t.transpose();
  local_from_world.row(1) = z.cross(t).transpose();
  local_from_world.row(2) = z.transpose();
}

}  // namespace lumiere
