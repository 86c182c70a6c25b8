// The reprojection residual of a known world point seen at a detected pixel,
// for Ceres (the shape of Ceres' examples: one functor per residual, the
// measurement const, a templated operator(), a static Create).
//
// Parameter blocks:
//   pose[6]       = angle-axis rotation (3) then translation (3) of cam_from_world
//   intrinsics[5] = f (fx, pixels), cx, cy, k1, k2
// Held constant: the aspect fy / fx and the distortion terms p1, p2, k3.
// Residual (pixels) = project(cam_from_world * X) - detected, with the
// OpenCV model of core/geometry/camera.h.
#pragma once

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <array>

namespace lumiere {

template <typename T>
void ProjectWithDistortion(const T* pose, const T* intrinsics, double aspect, double p1, double p2, double k3,
                           const T world[3], T pixel[2]) {
  T p[3];
  ceres::AngleAxisRotatePoint(pose, world, p);
  p[0] += pose[3], p[1] += pose[4], p[2] += pose[5];
  const T x = p[0] / p[2], y = p[1] / p[2];
  const T& k1 = intrinsics[3];
  const T& k2 = intrinsics[4];
  const T r2 = x * x + y * y;
  const T radial = T(1) + r2 * (k1 + r2 * (k2 + r2 * k3));
  const T xd = x * radial + T(2 * p1) * x * y + T(p2) * (r2 + T(2) * x * x);
  const T yd = y * radial + T(p1) * (r2 + T(2) * y * y) + T(2 * p2) * x * y;
  pixel[0] = intrinsics[0] * xd + intrinsics[1];
  pixel[1] = intrinsics[0] * T(aspect) * yd + intrinsics[2];
}

struct ReprojectionResidual {
  ReprojectionResidual(const Eigen::Vector3d& world, const Eigen::Vector2d& detected, double aspect,
                       double p1, double p2, double k3)
      : world_(world), detected_(detected), aspect_(aspect), p1_(p1), p2_(p2), k3_(k3) {}

  template <typename T>
  bool operator()(const T* pose, const T* intrinsics, T* residual) const {
    const T world[3] = {T(world_.x()), T(world_.y()), T(world_.z())};
    T pixel[2];
    ProjectWithDistortion(pose, intrinsics, aspect_, p1_, p2_, k3_, world, pixel);
    residual[0] = pixel[0] - T(detected_.x());
    residual[1] = pixel[1] - T(detected_.y());
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& world, const Eigen::Vector2d& detected,
                                     double aspect, double p1, double p2, double k3) {
    return new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 6, 5>(
        new ReprojectionResidual(world, detected, aspect, p1, p2, k3));
  }

 private:
  const Eigen::Vector3d world_;
  const Eigen::Vector2d detected_;
  const double aspect_, p1_, p2_, k3_;
};

}  // namespace lumiere
