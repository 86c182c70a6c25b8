#include "core/checks/usable_mask.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/io/obj_reader.h"

namespace lumiere {
namespace {

// A camera at the origin looking along +z at a square of side 1 at z = 2
// (facing the camera), in front of a large wall at z = 4.
Scene SquareBeforeWall() {
  Warnings warnings;
  return ParseObj(R"(v -0.5 -0.5 2
v -0.5 0.5 2
v 0.5 0.5 2
v 0.5 -0.5 2
v -10 -10 4
v -10 10 4
v 10 10 4
v 10 -10 4
o square
f 1 2 3 4
o wall
f 5 6 7 8
)",
                  "scene.obj", &warnings)
      .scene;
}

Camera TestCamera() {
  Camera c;
  c.width = 200, c.height = 160;
  c.fx = c.fy = 100, c.cx = 99.5, c.cy = 79.5;
  return c;
}

TEST(IndexMap, CountsThePixelCentresInsideTheProjection) {
  const IndexMap map = RenderIndexMap(SquareBeforeWall(), nullptr, TestCamera(), Rigid3d{});
  // The square projects to |u - cx| <= 25, |v - cy| <= 25: pixel centres
  // x in 75..124 and y in 55..104, 50 x 50 of them.
  size_t square = 0, wall = 0;
  for (uint16_t id : map.ids) square += id == 1, wall += id == 2;
  EXPECT_EQ(square, 2500u);
  EXPECT_EQ(wall, 200u * 160u - 2500u);
  EXPECT_EQ(map.at(99, 79), 1);
  EXPECT_EQ(map.at(0, 0), 2);
  EXPECT_NEAR(map.depth[size_t(79) * 200 + 99], 2.0, 1e-4);
  // The square's vertices run counter-clockwise seen from the camera: its front.
  EXPECT_EQ(map.front[size_t(79) * 200 + 99], 1);
}

TEST(IndexMap, TagPaperCoversTheSurfaceBehindIt) {
  TagSet tags;
  Tag t;
  t.id = 5;
  t.size = 0.4;
  // On the square, facing the camera (-z): right = -x seen from the front.
  t.corners = {Eigen::Vector3d(0.2, -0.2, 2), {-0.2, -0.2, 2}, {-0.2, 0.2, 2}, {0.2, 0.2, 2}};
  tags.tags = {t};
  ASSERT_TRUE(tags.tags[0].Normal().isApprox(Eigen::Vector3d(0, 0, -1)));
  const IndexMap map = RenderIndexMap(SquareBeforeWall(), &tags, TestCamera(), Rigid3d{});
  EXPECT_EQ(map.at(99, 79), kTagIndexBase + 5);
  // The paper is size * 10 / 8 = 0.5 wide: it covers the square's centre
  // but not the pixels 20 px off centre (0.4 m at z = 2).
  EXPECT_EQ(map.at(99 + 20, 79), 1);
  const auto legend = IndexLegend(SquareBeforeWall(), &tags);
  EXPECT_EQ(legend.back().first, 1005);
  EXPECT_EQ(legend.back().second, "tag:5");
}

TEST(UsableMask, ThickensContoursByTheRadius) {
  const IndexMap map = RenderIndexMap(SquareBeforeWall(), nullptr, TestCamera(), Rigid3d{});
  UsableMaskOptions options;
  options.radius = 3;
  const UsableMask mask = ComputeUsableMask(map, options);
  size_t square = 0;
  for (size_t i = 0; i < mask.usable.size(); ++i) square += mask.usable[i] && map.ids[i] == 1;
  // Contour pixels are the square's outer ring (distance 0); dropped are
  // distances 0, 1, 2: a 50 x 50 square keeps its inner 44 x 44.
  EXPECT_EQ(square, 44u * 44u);
  EXPECT_EQ(ContourRadius(0.0), 1);
  EXPECT_EQ(ContourRadius(0.3), 2);
  EXPECT_EQ(ContourRadius(1.2), 4);
}

TEST(UsableMask, SmallObjectsKeepTheirPixels) {
  const IndexMap map = RenderIndexMap(SquareBeforeWall(), nullptr, TestCamera(), Rigid3d{});
  UsableMaskOptions options;
  options.radius = 24;  // would leave the square 2 x 2 = 4 pixels
  const UsableMask mask = ComputeUsableMask(map, options);
  size_t square = 0;
  for (size_t i = 0; i < mask.usable.size(); ++i) square += mask.usable[i] && map.ids[i] == 1;
  EXPECT_EQ(square, 2500u);
  ASSERT_EQ(mask.unthickened.size(), 1u);
  EXPECT_EQ(mask.unthickened[0], 1);
}

}  // namespace
}  // namespace lumiere
