#include "core/geometry/camera.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

namespace lumiere {

bool Camera::HasDistortion() const {
  for (double d : distortion)
    if (d != 0.0) return true;
  return false;
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& xy) const {
  const auto [k1, k2, p1, p2, k3] = distortion;
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y};
}

std::optional<Eigen::Vector2d> Camera::Undistort(const Eigen::Vector2d& xy_distorted) const {
  if (!HasDistortion()) return xy_distorted;
  const auto [k1, k2, p1, p2, k3] = distortion;
  Eigen::Vector2d xy = xy_distorted;  // the undistorted guess
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double x = xy.x(), y = xy.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3));
    // d(radial)/d(r2)
    const double dradial = k1 + r2 * (2 * k2 + 3 * k3 * r2);
    Eigen::Matrix2d J;
    J(0, 0) = radial + 2 * x * x * dradial + 2 * p1 * y + 6 * p2 * x;
    J(0, 1) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    J(1, 0) = 2 * x * y * dradial + 2 * p1 * x + 2 * p2 * y;
    J(1, 1) = radial + 2 * y * y * dradial + 6 * p1 * y + 2 * p2 * x;
    const Eigen::Vector2d residual = Distort(xy) - xy_distorted;
    if (residual.norm() < 1e-14) return xy;
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    xy -= J.inverse() * residual;
    if (!xy.allFinite()) return std::nullopt;
  }
  if ((Distort(xy) - xy_distorted).norm() < 1e-10) return xy;
  return std::nullopt;
}

std::optional<Eigen::Vector2d> Camera::Project(const Eigen::Vector3d& p_cam) const {
  if (!(p_cam.z() > 0)) return std::nullopt;
  const Eigen::Vector2d xy_d = Distort(p_cam.head<2>() / p_cam.z());
  return Eigen::Vector2d(fx * xy_d.x() + cx, fy * xy_d.y() + cy);
}

std::optional<Eigen::Vector3d> Camera::Unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d xy_d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy);
  const auto xy = Undistort(xy_d);
  if (!xy) return std::nullopt;
  return Eigen::Vector3d(xy->x(), xy->y(), 1.0);
}

std::optional<Eigen::Vector2d> Camera::UndistortPixel(const Eigen::Vector2d& pixel) const {
  const auto ray = Unproject(pixel);
  if (!ray) return std::nullopt;
  return Eigen::Vector2d(fx * ray->x() + cx, fy * ray->y() + cy);
}

double Camera::FieldOfViewXDegrees() const { return 2 * std::atan2(width / 2.0, fx) * 180.0 / M_PI; }

double Camera::FieldOfViewYDegrees() const { return 2 * std::atan2(height / 2.0, fy) * 180.0 / M_PI; }

Camera ScaledCamera(const Camera& camera, double scale) {
  Camera out = camera;
  out.width = std::max(1, int(std::lround(camera.width * scale)));
  out.height = std::max(1, int(std::lround(camera.height * scale)));
  const double sx = double(out.width) / camera.width, sy = double(out.height) / camera.height;
  out.fx = camera.fx * sx;
  out.fy = camera.fy * sy;
  out.cx = (camera.cx + 0.5) * sx - 0.5;
  out.cy = (camera.cy + 0.5) * sy - 0.5;
  return out;
}

}  // namespace lumiere
