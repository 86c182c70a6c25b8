#include "core/raycaster.h"

#include <gtest/gtest.h>

#include "core/obj_reader.h"

namespace lumiere {
namespace {

Scene TwoSquares() {
  Warnings warnings;
  // A floor at z = 0 facing up, and a smaller square at z = 1 facing down.
  return ParseObj(R"(v 0 0 0
v 2 0 0
v 2 2 0
v 0 2 0
v 0.5 0.5 1
v 0.5 1.5 1
v 1.5 1.5 1
v 1.5 0.5 1
o floor
f 1 2 3 4
o panel
f 5 6 7 8
)", "scene.obj", &warnings).scene;
}

TEST(RayCaster, NearestHitWithSurfaceSideAndDistance) {
  const Scene scene = TwoSquares();
  const RayCaster caster(scene);
  auto hit = caster.Intersect({1, 1, 3}, {0, 0, -1});
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, 1);  // the panel, seen from its back (it faces down)
  EXPECT_FALSE(hit->front);
  EXPECT_NEAR(hit->t, 2.0, 1e-6);
  hit = caster.Intersect({1.8, 1.8, 3}, {0, 0, -1});
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, 0);
  EXPECT_TRUE(hit->front);
  EXPECT_TRUE(hit->normal.isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(caster.Intersect({5, 5, 3}, {0, 0, -1}));
}

TEST(RayCaster, OcclusionAlongASegment) {
  const Scene scene = TwoSquares();
  const RayCaster caster(scene);
  EXPECT_TRUE(caster.Occluded({1, 1, 0.001}, {0, 0, 1}, 0, 5));      // the panel blocks
  EXPECT_FALSE(caster.Occluded({1, 1, 0.001}, {0, 0, 1}, 0, 0.9));   // stops short of it
  EXPECT_FALSE(caster.Occluded({1.9, 1.9, 0.001}, {0, 0, 1}, 0, 5));  // beside it
}

TEST(RayCaster, ExtraSurfacesGetTheirOwnLabels) {
  const Scene scene = TwoSquares();
  const RayCaster caster(scene, {ExtraSurface{{{1.7, 1.7, 0.01}, {1.9, 1.7, 0.01}, {1.9, 1.9, 0.01}, {1.7, 1.9, 0.01}}}});
  EXPECT_EQ(caster.surface_count(), 3);
  const auto hit = caster.Intersect({1.8, 1.8, 3}, {0, 0, -1});
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, 2);
  EXPECT_NEAR(hit->t, 2.99, 1e-6);
}

}  // namespace
}  // namespace lumiere
