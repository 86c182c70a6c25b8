#include "core/rigid3.h"

namespace lumiere {

bool IsRotation(const Eigen::Matrix3d& R, double tolerance) {
  const double orthogonality =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthogonality <= tolerance && std::abs(R.determinant() - 1.0) <= tolerance;
}

}  // namespace lumiere
