// A rigid transform named by the frames it maps between (COLMAP's Rigid3d):
// `cam_from_world * p_world = p_cam`, composed as
// `c_from_a = c_from_b * b_from_a`.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lumiere {

struct Rigid3d {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return R * p + t; }

  Rigid3d operator*(const Rigid3d& b_from_a) const { return {R * b_from_a.R, R * b_from_a.t + t}; }

  Rigid3d Inverse() const { return {R.transpose(), -(R.transpose() * t)}; }

  // The origin of the source frame expressed in the target frame's inverse:
  // for cam_from_world, the camera centre in world coordinates.
  Eigen::Vector3d SourceOriginInTarget() const { return -(R.transpose() * t); }
};

// The pose of a camera at `centre` looking at `target` (OpenCV axes: z
// forward, y down), its x axis horizontal with respect to `up`.
Rigid3d CamFromWorldLookingAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                              const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

// True when R is a rotation: R^T R = I and det R = +1 within `tolerance`.
bool IsRotation(const Eigen::Matrix3d& R, double tolerance = 1e-6);

}  // namespace lumiere
