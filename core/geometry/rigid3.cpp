#include "core/geometry/rigid3.h"

namespace lumiere {

bool IsRotation(const Eigen::Matrix3d& R, double tolerance) {
  const double orthogonality = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthogonality <= tolerance && std::abs(R.determinant() - 1.0) <= tolerance;
}

Rigid3d CamFromWorldLookingAt(const Eigen::Vector3d& centre, const Eigen::Vector3d& target,
                              const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - centre).normalized();
  const Eigen::Vector3d x = z.cross(up).normalized();
  Rigid3d pose;
  pose.R.row(0) = x;
  pose.R.row(1) = z.cross(x);
  pose.R.row(2) = z;
  pose.t = -pose.R * centre;
  return pose;
}

}  // namespace lumiere
