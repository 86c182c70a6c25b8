// Form factors against Howell's catalogue of closed forms (values as the method
// lists them).
#include "core/render/form_factor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/test_loops.h"
#include "core/geometry/raycaster.h"
#include "core/io/obj_reader.h"

namespace lumiere {
namespace {

// The tolerance the form-factor accuracy goal sets for every method at its default setting.
constexpr double kRelative = 0.01;
constexpr int kPatchSamples = 16;

TEST(FormFactor, PointUnderTheCentreOfAUnitSquare) {
  Loop square = {{-0.5, -0.5, 1}, {-0.5, 0.5, 1}, {0.5, 0.5, 1}, {0.5, -0.5, 1}};  // faces -z
  const double f = PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, square);
  EXPECT_NEAR(f, 0.239456, 0.239456 * 1e-5);  // the closed form is exact here
}

TEST(FormFactor, EqualParallelUnitSquaresAtUnitDistance) {
  const double f =
      PolygonToPolygonFormFactor(Rectangle(1, 1, 0, false), Rectangle(1, 1, 1, true), kPatchSamples);
  EXPECT_NEAR(f, 0.199825, 0.199825 * kRelative);
}

TEST(FormFactor, ParallelPlatesOneByOneAndAHalfHalfApart) {
  const double f =
      PolygonToPolygonFormFactor(Rectangle(1, 1.5, 0, false), Rectangle(1, 1.5, 0.5, true), kPatchSamples);
  EXPECT_NEAR(f, 0.475576, 0.475576 * kRelative);
}

TEST(FormFactor, PerpendicularUnitSquaresSharingAnEdge) {
  const Loop floor = Rectangle(1, 1, 0, false);                    // faces +z
  const Loop wall = {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}};  // x = 0, faces +x
  const double f = PolygonToPolygonFormFactor(floor, wall, kPatchSamples);
  EXPECT_NEAR(f, 0.200044, 0.200044 * kRelative);
}

TEST(FormFactor, CoaxialDiscsOfRadiusEqualToTheirDistance) {
  const double f = PolygonToPolygonFormFactor(Disc(1, 0, 128, false), Disc(1, 1, 128, true), kPatchSamples);
  EXPECT_NEAR(f, 0.381966, 0.381966 * kRelative);
}

TEST(FormFactor, BacksAndPolygonsBehindTheReceiverGiveNothing) {
  const Loop facing_up = Rectangle(1, 1, 1, false);  // x at the origin sees its back
  EXPECT_EQ(PointToPolygonFormFactor({0.5, 0.5, 0}, {0, 0, 1}, facing_up), 0.0);
  const Loop below = Rectangle(1, 1, -1, false);  // behind the receiver's plane
  EXPECT_EQ(PointToPolygonFormFactor({0.5, 0.5, 0}, {0, 0, 1}, below), 0.0);
}

TEST(FormFactor, HalfAPolygonAcrossTheHorizonIsClipped) {
  // A wall standing on the receiver's plane seen from a point at its foot:
  // clipping to the horizon keeps only the part above.
  const Loop wall = {{1, -1, -1}, {1, 1, -1}, {1, 1, 1}, {1, -1, 1}};  // x = 1, faces -x
  const Loop upper = {{1, -1, 0}, {1, 1, 0}, {1, 1, 1}, {1, -1, 1}};
  EXPECT_NEAR(PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, wall),
              PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, upper), 1e-12);
}

TEST(FormFactor, AClosedRoomSumsToOne) {
  // From a point inside a closed box every direction ends on a wall.
  Warnings w;
  const Scene box = ParseObj(R"(v 0 0 0
v 2 0 0
v 2 3 0
v 0 3 0
v 0 0 1.5
v 2 0 1.5
v 2 3 1.5
v 0 3 1.5
o floor
f 1 2 3 4
o ceiling
f 5 8 7 6
o a
f 1 5 6 2
o b
f 2 6 7 3
o c
f 3 7 8 4
o d
f 4 8 5 1
)",
                             "box.obj", &w)
                        .scene;
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(1, 1.5, 0.0), Eigen::Vector3d(0.3, 2.7, 0.0)}) {
    double sum = 0;
    for (const Object& o : box.objects) {
      Loop loop;
      for (int i : o.polygons[0].position) loop.push_back(box.positions[i]);
      sum += PointToPolygonFormFactor(x, {0, 0, 1}, loop);
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
}

TEST(FormFactor, VisibilityCountsUnoccludedTargets) {
  Warnings w;
  const Scene scene =
      ParseObj("v -1 -1 1\nv -1 1 1\nv 1 1 1\nv 1 -1 1\no blocker\nf 1 2 3 4\n", "b.obj", &w).scene;
  const RayCaster caster(scene);
  const Eigen::Vector3d up(0, 0, 1);
  EXPECT_EQ(Visibility(caster, {0, 0, 0}, up, {{0, 0, 2}, {3, 0, 2}}), 0.5);
  EXPECT_EQ(Visibility(caster, {0, 0, 0}, up, {{0, 0, 0.5}}), 1.0);
  // Targets below the tangent plane do not count.
  EXPECT_EQ(Visibility(caster, {0, 0, 0}, up, {{3, 0, 2}, {0, 0, -2}}), 1.0);
}

TEST(FormFactor, TrianglePointsAreStratified) {
  const auto points = TrianglePoints({Eigen::Vector3d(0, 0, 0), {1, 0, 0}, {0, 1, 0}}, 3);
  EXPECT_EQ(points.size(), 9u);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p / 9.0;
  EXPECT_TRUE(mean.isApprox(Eigen::Vector3d(1.0 / 3, 1.0 / 3, 0)));
}

}  // namespace
}  // namespace lumiere
