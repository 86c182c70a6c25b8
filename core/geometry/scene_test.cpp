#include "core/geometry/scene.h"

#include <gtest/gtest.h>

#include <cmath>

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

// A convex polygon takes the linear fan; it is the triangulation ear
// clipping made of it (the fan from the last vertex), and a many-sided one
// written with 7 decimals still counts as convex.
TEST(Scene, ConvexPolygonsAreAFanFromTheLastVertex) {
  std::vector<Eigen::Vector3d> hexagon;
  for (int k = 0; k < 6; ++k) hexagon.emplace_back(std::cos(k * M_PI / 3), std::sin(k * M_PI / 3), 0);
  EXPECT_TRUE(IsConvexLoop(hexagon));
  const auto triangles = TriangulateLoop(hexagon);
  const std::vector<std::array<int, 3>> fan = {{5, 0, 1}, {5, 1, 2}, {5, 2, 3}, {3, 4, 5}};
  EXPECT_EQ(triangles, fan);
  std::vector<Eigen::Vector3d> disc;
  const int n = 100000;
  for (int k = 0; k < n; ++k)
    disc.emplace_back(std::round(0.3 * std::cos(2 * M_PI * k / n) * 1e7) / 1e7,
                      std::round(0.3 * std::sin(2 * M_PI * k / n) * 1e7) / 1e7, 0);
  EXPECT_TRUE(IsConvexLoop(disc));
  double area = 0;  // the fan's slivers near the apex may round to nothing: the area is what counts
  for (const auto& t : TriangulateLoop(disc)) area += TriangleArea2d(disc, t, Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(area, 0.5 * NewellNormal(disc).z(), 1e-9);
  const std::vector<Eigen::Vector3d> l_shape = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0},
                                                {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
  EXPECT_FALSE(IsConvexLoop(l_shape));
}

TEST(Scene, CornerNormalFacesLeaveOutNormalsNoCurveCouldHave) {
  Scene scene;
  scene.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const double k = 1 / std::sqrt(3.0);
  // A box's corner as a smooth-shaded export writes it: 54.7 degrees off.
  scene.normals = {{0.34, 0, 0.94}, {-k, -k, k}};
  Object object;
  Polygon p;
  p.position = {0, 1, 2, 3};
  p.normal = {0, 0, 0, 0};
  p.texcoord = {-1, -1, -1, -1};
  object.polygons = {p};
  object.triangles = {{{0, 1, 2}, 0}, {{0, 2, 3}, 0}};
  scene.objects = {object};
  EXPECT_EQ(CornerNormalFaces(scene).size(), 2u);  // 20 degrees: shaded
  scene.objects[0].polygons[0].normal = {1, 1, 1, 1};
  EXPECT_TRUE(CornerNormalFaces(scene).empty());
}

}  // namespace
}  // namespace lumiere
