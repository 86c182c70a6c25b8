#include "core/render/synthetic.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "core/geometry/surfaces.h"
#include "core/geometry/test_shapes.h"
#include "core/io/obj_reader.h"
#include "core/render/mesh.h"

namespace lumiere {
namespace {

// The mean angle (radians) between the traced normal and the sphere's own
// at the hit, over rays from a point outside aimed at points of the sphere.
double MeanNormalError(bool smooth) {
  Warnings warnings;
  const Scene scene = ParseObj(SphereObj(0.5, 12, smooth), "ball.obj", &warnings).scene;
  MeshOptions options;
  options.element_size = 0.05;
  const Mesh mesh = BuildMesh(scene, options);
  const SurfaceTracer tracer(scene, nullptr, mesh, SyntheticOptions{});
  PixelGeometry g = tracer.Allocate(1, 1);
  std::mt19937 random(3);
  std::uniform_real_distribution<double> u(-0.35, 0.35);
  const Eigen::Vector3d eye(0.3, -0.2, 3.0);
  double sum = 0;
  int hits = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3d target(u(random), u(random), 0.0);
    const auto hit = tracer.Trace(eye, (target - eye).normalized(), 0.0, &g, 0);
    if (!hit) continue;
    sum += std::acos(std::clamp(hit->normal.dot(hit->point.normalized()), -1.0, 1.0));
    ++hits;
  }
  EXPECT_GT(hits, 1900);
  return sum / std::max(hits, 1);
}

TEST(SurfaceTracer, CornerNormalsGiveTheCurvedSurfacesOwnNormal) {
  // A sphere of 24 x 12 flat faces (15 degrees each): the faces' own normals
  // are off by about 4 degrees on average. Its corners' normals are their
  // positions over r, so interpolated with a point's barycentric weights they
  // give that point over r: the sphere's normal there, exactly (the point
  // lies 1e-5 m off the face).
  const double flat = MeanNormalError(false), smooth = MeanNormalError(true);
  std::printf("mean normal error: flat %.3f deg, vn %.5f deg\n", flat * 180 / M_PI, smooth * 180 / M_PI);
  EXPECT_GT(flat, 2.0 * M_PI / 180);
  EXPECT_LT(smooth, 0.01 * M_PI / 180);
}

TEST(SurfaceTracer, AMergedSmoothCurveIsShadedAsTheCurve) {
  // Two faces of a cylinder of radius 3 m (5.4 cm wide each, their corners'
  // normals exact), merged into one flat polygon (within 1 mm): rays from
  // above see the faces' interpolated normals, not the polygon's.
  const std::string obj = CurvedStripObj(true);
  Warnings warnings;
  Scene scene = ParseObj(obj, "strip.obj", &warnings).scene;
  MergeCoplanar(&scene);
  ASSERT_EQ(scene.objects[0].polygons.size(), 1u);
  const Mesh mesh = BuildMesh(scene, MeshOptions{});
  const SurfaceTracer tracer(scene, nullptr, mesh, SyntheticOptions{});
  PixelGeometry g = tracer.Allocate(1, 1);
  double worst = 0, flat_worst = 0;
  for (double x : {-0.045, -0.02, 0.0, 0.02, 0.045}) {
    const auto hit = tracer.Trace({x, 0.5, 1.0}, {0, 0, -1}, 0.0, &g, 0);
    ASSERT_TRUE(hit);
    const Eigen::Vector3d curve(x / 3, 0, std::sqrt(1 - x * x / 9));  // the cylinder's normal at x
    worst = std::max(worst, std::acos(std::min(1.0, hit->normal.dot(curve))));
    flat_worst = std::max(flat_worst, std::acos(std::min(1.0, mesh.elements[0].normal.dot(curve))));
  }
  std::printf("largest normal error: %.4f deg (the flat polygon's %.4f deg)\n", worst * 180 / M_PI,
              flat_worst * 180 / M_PI);
  EXPECT_GT(flat_worst, 0.8 * M_PI / 180);
  EXPECT_LT(worst, 0.1 * flat_worst);
}

TEST(SurfaceTracer, LightFromBehindTheFaceItselfIsBlockedWhateverItsShadingNormal) {
  // A floor facing +z whose corner normals lean 20 degrees towards +x, and a
  // lamp at x 1-1.5 just below the floor's plane (z -0.1), facing it: in
  // front of the shading plane, behind the face. No light reaches the point.
  const double s = std::sin(20 * M_PI / 180), c = std::cos(20 * M_PI / 180);
  const std::string vn = "vn " + std::to_string(s) + " 0 " + std::to_string(c) + "\n";
  std::string obj = "o floor\nusemtl floor\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n" + vn +
                    "f 1//1 2//1 3//1 4//1\n"
                    "o lamp\nusemtl lamp\nv 1.5 -0.5 -0.1\nv 1.5 0.5 -0.1\nv 1 0.5 -0.3\nv 1 -0.5 -0.3\n"
                    "f 5 6 7 8\n";
  Warnings warnings;
  Scene scene = ParseObj(obj, "floor.obj", &warnings).scene;
  Material& lamp = scene.materials[*scene.FindMaterial("lamp")];
  lamp.Ke = Eigen::Vector3d::Constant(10), lamp.defined = true;
  const Mesh mesh = BuildMesh(scene, MeshOptions{});
  const SurfaceTracer tracer(scene, nullptr, mesh, SyntheticOptions{});
  PixelGeometry g = tracer.Allocate(1, 1);
  const auto hit = tracer.Trace({0.2, 0.0, 1.0}, {0, 0, -1}, 0.0, &g, 0);
  ASSERT_TRUE(hit);
  EXPECT_GT(hit->normal.x(), 0.3);  // shaded by the leaning normal
  ASSERT_EQ(g.emitters.size(), 1u);
  EXPECT_EQ(g.g[0], 0.0f);
}

}  // namespace
}  // namespace lumiere
