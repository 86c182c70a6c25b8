#include "core/geometry/scene.h"

#include <gtest/gtest.h>

namespace lumiere {
namespace {

double TriangleArea2d(const std::vector<Eigen::Vector3d>& loop, const std::array<int, 3>& t,
                      const Eigen::Vector3d& normal) {
  return 0.5 * (loop[t[1]] - loop[t[0]]).cross(loop[t[2]] - loop[t[0]]).dot(normal);
}

TEST(Scene, NewellNormalIsTwiceTheAreaAlongTheFront) {
  // Counter-clockwise seen from +z: the front faces +z.
  const std::vector<Eigen::Vector3d> square = {{0, 0, 0}, {2, 0, 0}, {2, 3, 0}, {0, 3, 0}};
  EXPECT_TRUE(NewellNormal(square).isApprox(Eigen::Vector3d(0, 0, 12)));
}

TEST(Scene, TriangulatesAConcavePolygonWithItsOrientation) {
  // An L shape of area 3, counter-clockwise seen from +z (front +z).
  const std::vector<Eigen::Vector3d> l_shape = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                                {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
  const auto triangles = TriangulateLoop(l_shape);
  ASSERT_EQ(triangles.size(), 4u);
  double area = 0;
  for (const auto& t : triangles) {
    const double a = TriangleArea2d(l_shape, t, Eigen::Vector3d::UnitZ());
    EXPECT_GT(a, 0) << "every triangle keeps the polygon's front";
    area += a;
  }
  EXPECT_NEAR(area, 3.0, 1e-12);
}

TEST(Scene, DropsZeroAreaEarsOfCollinearRuns) {
  // A triangle with an extra vertex in the middle of one edge.
  const std::vector<Eigen::Vector3d> loop = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {1, 1, 0}};
  const auto triangles = TriangulateLoop(loop);
  double area = 0;
  for (const auto& t : triangles) area += TriangleArea2d(loop, t, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(area, 1.0, 1e-12);
  for (const auto& t : triangles) EXPECT_GT(TriangleArea2d(loop, t, Eigen::Vector3d::UnitZ()), 0);
}

TEST(Scene, DegenerateLoopsGiveNoTriangles) {
  EXPECT_TRUE(TriangulateLoop({{0, 0, 0}, {1, 1, 1}}).empty());
  EXPECT_TRUE(TriangulateLoop({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}}).empty());
}

}  // namespace
}  // namespace lumiere
