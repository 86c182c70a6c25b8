#include "core/geometry/rigid3.h"

#include <gtest/gtest.h>

namespace lumiere {
namespace {

Rigid3d Make(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  return {Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(), t};
}

TEST(Rigid3d, ComposesByFrameNames) {
  const Rigid3d b_from_a = Make(0.3, {1, 2, 3}, {0.1, -0.2, 0.5});
  const Rigid3d c_from_b = Make(-1.1, {0, 1, 0}, {2, 0, -1});
  const Rigid3d c_from_a = c_from_b * b_from_a;
  const Eigen::Vector3d p_a(0.4, -3, 2);
  EXPECT_TRUE((c_from_a * p_a).isApprox(c_from_b * (b_from_a * p_a), 1e-12));
}

TEST(Rigid3d, InverseUndoes) {
  const Rigid3d cam_from_world = Make(0.7, {0.2, -1, 0.4}, {1, 2, 3});
  const Eigen::Vector3d p(5, -1, 0.25);
  EXPECT_TRUE((cam_from_world.Inverse() * (cam_from_world * p)).isApprox(p, 1e-12));
  // The camera centre maps to the camera frame's origin.
  EXPECT_LT((cam_from_world * cam_from_world.SourceOriginInTarget()).norm(), 1e-12);
}

TEST(Rigid3d, IsRotationRejectsReflectionsAndScales) {
  EXPECT_TRUE(IsRotation(Make(2.0, {1, 1, 0}, {0, 0, 0}).R));
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1;
  EXPECT_FALSE(IsRotation(reflection));
  EXPECT_FALSE(IsRotation(1.01 * Eigen::Matrix3d::Identity()));
}

}  // namespace
}  // namespace lumiere
