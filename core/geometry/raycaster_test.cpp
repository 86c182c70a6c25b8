#include "core/geometry/raycaster.h"

#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include "core/io/obj_reader.h"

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
)",
                  "scene.obj", &warnings)
      .scene;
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
  EXPECT_TRUE(caster.Occluded({1, 1, 0.001}, {0, 0, 1}, 0, 5));       // the panel blocks
  EXPECT_FALSE(caster.Occluded({1, 1, 0.001}, {0, 0, 1}, 0, 0.9));    // stops short of it
  EXPECT_FALSE(caster.Occluded({1.9, 1.9, 0.001}, {0, 0, 1}, 0, 5));  // beside it
}

TEST(RayCaster, ExtraSurfacesGetTheirOwnLabels) {
  const Scene scene = TwoSquares();
  const RayCaster caster(
      scene, {ExtraSurface{{{1.7, 1.7, 0.01}, {1.9, 1.7, 0.01}, {1.9, 1.9, 0.01}, {1.7, 1.9, 0.01}}}});
  EXPECT_EQ(caster.surface_count(), 3);
  const auto hit = caster.Intersect({1.8, 1.8, 3}, {0, 0, -1});
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->surface, 2);
  EXPECT_NEAR(hit->t, 2.99, 1e-6);
}

TEST(RayCaster, CountsEveryRayTraced) {
  const Scene scene = TwoSquares();
  const RayCaster caster(scene);
  const uint64_t before = RayCaster::RaysTraced();
  for (int i = 0; i < 7; ++i) caster.Intersect({0.1 + 0.25 * i, 1, 3}, {0, 0, -1});  // hits and misses alike
  for (int i = 0; i < 5; ++i) caster.Occluded({1, 1, 0.001}, {0, 0, 1}, 0, 0.2 * i);
  EXPECT_EQ(RayCaster::RaysTraced() - before, 12u);
  const RayCaster other(scene);  // the count is the process's, over every caster
  other.Intersect({1, 1, 3}, {0, 0, -1});
  EXPECT_EQ(RayCaster::RaysTraced() - before, 13u);
}

TEST(RayCaster, CountsRaysOfEveryThreadAliveOrEnded) {
  const Scene scene = TwoSquares();
  const RayCaster caster(scene);
  const uint64_t before = RayCaster::RaysTraced();
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&caster] {
      for (int i = 0; i < 1000; ++i) caster.Occluded({1, 1, 0.001}, {0, 0, 1}, 0, 5);
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(RayCaster::RaysTraced() - before, 4000u);  // the threads have ended
  // A thread still alive (idle, waiting to end) is counted too.
  std::mutex mutex;
  std::condition_variable changed;
  bool traced = false, finish = false;
  std::thread alive([&] {
    for (int i = 0; i < 250; ++i) caster.Intersect({1, 1, 3}, {0, 0, -1});
    std::unique_lock<std::mutex> lock(mutex);
    traced = true;
    changed.notify_all();
    changed.wait(lock, [&] { return finish; });
  });
  {
    std::unique_lock<std::mutex> lock(mutex);
    changed.wait(lock, [&] { return traced; });
    EXPECT_EQ(RayCaster::RaysTraced() - before, 4250u);
    finish = true;
    changed.notify_all();
  }
  alive.join();
  EXPECT_EQ(RayCaster::RaysTraced() - before, 4250u);
}

// A closed room (2 m, faces inward) with a cube of 0.6 m in it: the walls,
// a convex block and its supporting planes.
Scene RoomWithBlock() {
  Warnings warnings;
  return ParseObj(R"(v 0 0 0
v 2 0 0
v 2 2 0
v 0 2 0
v 0 0 2
v 2 0 2
v 2 2 2
v 0 2 2
v 0.7 0.7 0
v 1.3 0.7 0
v 1.3 1.3 0
v 0.7 1.3 0
v 0.7 0.7 0.6
v 1.3 0.7 0.6
v 1.3 1.3 0.6
v 0.7 1.3 0.6
o room
f 1 2 3 4
f 5 8 7 6
f 1 5 6 2
f 2 6 7 3
f 3 7 8 4
f 4 8 5 1
o block
f 13 14 15 16
f 9 10 14 13
f 10 11 15 14
f 11 12 16 15
f 12 9 13 16
)",
                  "scene.obj", &warnings)
      .scene;
}

// OccluderPlanes never calls a pair clear where a ray between them is
// blocked: random pairs of small point sets, in the air and on the walls
// (exactly on them, and 1e-5 m off as the radiosity's ray origins are).
TEST(OccluderPlanes, NeverClearsABlockedSegment) {
  const Scene scene = RoomWithBlock();
  const RayCaster caster(scene);
  const OccluderPlanes planes(caster);
  std::mt19937 random(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto point_set = [&] {
    Eigen::Vector3d centre(2 * unit(random), 2 * unit(random), 2 * unit(random));
    const int wall = int(6 * unit(random));  // 0-2: on the plane x, y or z = 0; 3-5: in the air
    const double off = unit(random) < 0.5 ? 0.0 : 1e-5;
    if (wall < 3) centre[wall] = off;
    std::vector<Eigen::Vector3d> points;
    for (int k = 0; k < 4; ++k) {
      Eigen::Vector3d p =
          centre + Eigen::Vector3d(0.1 * unit(random), 0.1 * unit(random), 0.1 * unit(random));
      if (wall < 3) p[wall] = off;
      points.push_back(p.cwiseMin(2.0));
    }
    return points;
  };
  int cleared = 0, blocked = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const auto a = point_set(), b = point_set();
    const bool may = planes.MayOcclude(planes.Classify(a), planes.Classify(b));
    for (const auto& p : a)
      for (const auto& q : b) {
        const double length = (q - p).norm();
        if (length < 1e-3) continue;
        const bool occluded = caster.Occluded(p, (q - p) / length, 1e-4, length - 1e-4);
        blocked += occluded;
        if (occluded) {
          ASSERT_TRUE(may) << "trial " << trial;
        }
      }
    cleared += !may;
  }
  // The test is of use: it clears a good share of the pairs, and rays are blocked.
  EXPECT_GT(cleared, 400);
  EXPECT_GT(blocked, 1000);
  RecordProperty("cleared", cleared);
}

}  // namespace
}  // namespace lumiere
