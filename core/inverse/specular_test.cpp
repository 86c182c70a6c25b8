#include "core/inverse/specular.h"

#include <gtest/gtest.h>

#include "core/geometry/test_shapes.h"
#include "core/inverse/ward.h"
#include "core/io/obj_reader.h"

namespace lumiere {
namespace {

// A 1 m square floor (z = 0, facing up) under a 0.1 m square lamp at z = 1
// (facing down) centred over (0.5, 0.75); a camera at (0.5, 0.25, 1) looking
// at the floor's centre, where the lamp's mirror image is.
struct MirrorScene {
  Scene scene;
  Camera camera;
  Rigid3d cam_from_world;
  MirrorScene() {
    Warnings w;
    const std::string obj = R"(
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0.45 0.7 1
v 0.55 0.7 1
v 0.55 0.8 1
v 0.45 0.8 1
o floor
f 1 2 3 4
o lamp
usemtl lamp
f 5 8 7 6
)";
    scene = ParseObj(obj, "mirror.obj", &w).scene;
    scene.materials[0].Ke = Eigen::Vector3d(10, 5, 2);
    scene.materials[0].defined = true;
    camera.width = camera.height = 101;
    camera.fx = camera.fy = 200;
    camera.cx = camera.cy = 50;
    cam_from_world = CamFromWorldLookingAt({0.5, 0.25, 1}, {0.5, 0.5, 0}, {0, 1, 0});
  }
};

ForwardOptions Options() {
  ForwardOptions o;
  o.radiosity.mesh.element_size = 0.25;
  return o;
}

size_t CentrePixel(const Camera& c) { return size_t(50) * c.width + 50; }

// An 11 x 11 pixel camera of 10 px focal length (for scenes whose pixels do not matter).
Camera SmallCamera() {
  Camera camera;
  camera.width = camera.height = 11;
  camera.fx = camera.fy = 10;
  camera.cx = camera.cy = 5;
  return camera;
}

// The mirror direction of the floor's centre hits the lamp's front: R = Ke.
TEST(Specular, MirrorDirectionSeesTheLampsRadiance) {
  const MirrorScene s;
  const ForwardModel forward(s.scene, nullptr, s.camera, s.cam_from_world, Options());
  const size_t centre = CentrePixel(s.camera);
  ASSERT_EQ(forward.pixels().object[centre], 0);
  const SpecularView view = ComputeSpecularView(forward, {centre, 0}, SpecularOptions{});
  EXPECT_EQ(view.reflected.object[0], 1);
  const std::vector<Eigen::Vector3d> rho = {Eigen::Vector3d::Constant(0.5), Eigen::Vector3d::Zero()};
  const auto result = forward.Render(rho, forward.SceneKe());
  const auto R = ReflectedRadiance(forward, view, result, rho, forward.SceneKe());
  EXPECT_NEAR((R[0] - Eigen::Vector3d(10, 5, 2)).norm(), 0, 1e-6);
  EXPECT_TRUE(MirrorSeesEmitter(forward, centre));
  // Pixel 0 (a corner of the view) reflects into the empty sky.
  EXPECT_FALSE(MirrorSeesEmitter(forward, 0));
}

// The glossy direct term against the integral over the lamp by a fine
// midpoint rule (200 x 200 points): Ke sum f_s(l, v) cos(theta_l) cos(theta_e) dA / r^2.
TEST(Specular, GlossyDirectIntegratesTheLobeOverTheLamp) {
  const MirrorScene s;
  const ForwardModel forward(s.scene, nullptr, s.camera, s.cam_from_world, Options());
  const size_t centre = CentrePixel(s.camera);
  const SpecularView view = ComputeSpecularView(forward, {centre}, SpecularOptions{});
  const Eigen::Vector3d x(0.5, 0.5, 0), camera(0.5, 0.25, 1);
  const Eigen::Vector3d v = (camera - x).normalized();
  const WardFrame frame(Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX());
  for (double alpha : {0.05, 0.1, 0.3}) {
    double integral = 0;
    const int n = 200;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const Eigen::Vector3d y(0.45 + 0.1 * (a + 0.5) / n, 0.7 + 0.1 * (b + 0.5) / n, 1.0);
        const Eigen::Vector3d l = (y - x).normalized();
        const double r2 = (y - x).squaredNorm();
        integral += WardSpecular(frame.ToLocal(l), frame.ToLocal(v), alpha, alpha) * l.z() * l.z() / r2 *
                    (0.01 / (n * n));
      }
    const Eigen::Vector3d expected = Eigen::Vector3d(10, 5, 2) * integral;
    const Eigen::Vector3d D =
        GlossyDirect(view, 0, forward.SceneKe(), alpha, alpha, Eigen::Vector3d::UnitX());
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(D[c], expected[c], 0.01 * expected[c]) << "alpha " << alpha;
  }
}

// Light through a mirror, against the closed form of the lamp's image: a
// 0.1 m lamp at z = 1 facing down over a mirror floor, and a 0.2 m receiver
// at z = 1 facing down, 0.5 m beside it. Irradiance = rs Ke A cos cos / r^2
// to the lamp's image at z = -1 (small source: within 2%).
// A 0.1 m lamp over a mirror floor whose faces are `floor`, and a receiver
// beside the lamp (MirrorLightIsTheLampsImage below).
Scene LampOverMirror(const std::string& floor) {
  Warnings w;
  const std::string obj = R"(
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0.45 0.7 1
v 0.55 0.7 1
v 0.55 0.8 1
v 0.45 0.8 1
v 0.4 0.15 1
v 0.6 0.15 1
v 0.6 0.35 1
v 0.4 0.35 1
o floor
)" + floor + R"(
o lamp
usemtl lamp
f 5 8 7 6
usemtl wall
o receiver
f 9 12 11 10
)";
  Scene scene = ParseObj(obj, "mirror_light.obj", &w).scene;
  scene.materials[0].Ke = Eigen::Vector3d(10, 5, 2);
  scene.materials[0].defined = true;
  return scene;
}

// Each face of a mirror reflects the lamp in its own plane, seen through
// that face only: the floor as two triangles throws the light it throws as
// one quad (each triangle counted the whole image before, twice the light;
// a sphere's hundreds of faces many times).
TEST(Specular, MirrorLightOfAMirrorOfManyFacesIsCountedOnce) {
  const Camera camera = SmallCamera();
  std::vector<double> received;
  for (const std::string& floor :
       {std::string("f 1 2 3 4"), std::string("f 1 2 3\nf 1 3 4"), std::string("f 1 2 4\nf 2 3 4")}) {
    const Scene scene = LampOverMirror(floor);
    const ForwardModel forward(scene, nullptr, camera, CamFromWorldLookingAt({0.5, -1, 0.5}, {0.5, 0.5, 0.5}),
                               Options());
    const MirrorLight light = ComputeMirrorLight(forward, {0}, 8);
    const auto h = light.Irradiance({Eigen::Vector3d::Ones()}, forward.SceneKe());
    const Mesh& mesh = forward.system().mesh();
    for (size_t i = 0; i < mesh.elements.size(); ++i)
      if (mesh.elements[i].object == 2) received.push_back(h[i].x());
  }
  ASSERT_EQ(received.size(), 3u);
  EXPECT_GT(received[0], 0);
  EXPECT_NEAR(received[1], received[0], 1e-6 * received[0]);
  EXPECT_NEAR(received[2], received[0], 1e-6 * received[0]);
}

TEST(Specular, MirrorLightIsTheLampsImage) {
  const Scene scene = LampOverMirror("f 1 2 3 4");
  const Camera camera = SmallCamera();
  const ForwardModel forward(scene, nullptr, camera, CamFromWorldLookingAt({0.5, -1, 0.5}, {0.5, 0.5, 0.5}),
                             Options());
  const MirrorLight light = ComputeMirrorLight(forward, {0}, 8);
  const Eigen::Vector3d rs(0.9, 0.8, 0.7);
  const auto h = light.Irradiance({rs}, forward.SceneKe());
  const Mesh& mesh = forward.system().mesh();
  const Eigen::Vector3d x(0.5, 0.25, 1), image(0.5, 0.75, -1);
  const Eigen::Vector3d d = (image - x).normalized();
  const double expected = 0.01 * (-d.z()) * (-d.z()) / (image - x).squaredNorm();
  int receivers = 0;
  for (size_t i = 0; i < mesh.elements.size(); ++i) {
    if (mesh.elements[i].object == 2) {
      ++receivers;
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(h[i][c], rs[c] * forward.SceneKe()[1][c] * expected, 0.02 * h[i][c] + 1e-9);
    } else if (mesh.elements[i].object == 0) {
      EXPECT_EQ(h[i].norm(), 0.0);  // the mirror does not light itself
    }
  }
  EXPECT_EQ(receivers, 1);
}

// A closed unit cube whose floor is a perfect mirror and whose five other
// faces emit Ke 1 and reflect rho 0.5: the mirror and the cube make the
// closed 1 x 1 x 2 box of the cube and its image, uniform, so every wall's
// radiosity is pi Ke / (1 - rho) = 2 pi. Without the light the mirror
// reflects, the walls lose what falls on the floor.
TEST(Specular, MirrorInAFurnaceKeepsTheRadiosityUniform) {
  Warnings w;
  const std::string obj = kUnitCubeVertices + R"(
o mirror
f 1 2 3 4
o walls
usemtl glow
f 8 7 6 5
f 1 4 8 5
f 6 7 3 2
f 5 6 2 1
f 4 3 7 8
)";
  Scene scene = ParseObj(obj, "mirror_furnace.obj", &w).scene;
  scene.materials[0].Ke = Eigen::Vector3d(1, 1, 1);
  scene.materials[0].defined = true;
  const Camera camera = SmallCamera();
  const ForwardModel forward(scene, nullptr, camera,
                             CamFromWorldLookingAt({0.5, 0.5, 0.9}, {0.5, 0.5, 0}, {0, 1, 0}), Options());
  const MirrorLight light = ComputeMirrorLight(forward, {0}, 8);
  const std::vector<Eigen::Vector3d> rs = {Eigen::Vector3d::Ones()};
  const std::vector<Eigen::Vector3d> rho = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.5)};
  const auto extra = light.Irradiance(rs, forward.SceneKe());
  const ReflectedLinks links = light.Links(rs);
  const RadiositySolution with = forward.system().Solve(scene, rho, nullptr, &extra, &links);
  const RadiositySolution without = forward.system().Solve(scene, rho);
  const Mesh& mesh = forward.system().mesh();
  double lowest_without = 1e9;
  for (size_t i = 0; i < mesh.elements.size(); ++i) {
    if (mesh.elements[i].object != 1) continue;
    EXPECT_NEAR(with.B[i].x(), 2 * M_PI, 2 * M_PI * 0.01) << "element " << i;
    lowest_without = std::min(lowest_without, without.B[i].x());
  }
  EXPECT_LT(lowest_without, 2 * M_PI * 0.9);
}

// The room's light through a lobe (LobeRadiance) in a closed unit cube seen
// from above its floor's centre: with every element at radiosity pi (radiance
// 1), E is the lobe's albedo (WardAlbedo, by a finer rule); with only the
// ceiling lit, a narrow lobe about the near-vertical mirror direction still
// sees all of it, and a broad one less.
TEST(Specular, LobeRadianceIsTheLobesAlbedoInAUniformRoom) {
  Warnings w;
  const std::string obj = kUnitCubeVertices + R"(
o floor
f 1 2 3 4
o ceiling
f 8 7 6 5
o walls
f 1 4 8 5
f 6 7 3 2
f 5 6 2 1
f 4 3 7 8
)";
  const Scene scene = ParseObj(obj, "lobe_room.obj", &w).scene;
  const Camera camera = SmallCamera();
  const ForwardModel forward(scene, nullptr, camera,
                             CamFromWorldLookingAt({0.5, 0.4, 0.9}, {0.5, 0.5, 0}, {0, 1, 0}), Options());
  const size_t centre = 5 * 11 + 5;
  ASSERT_EQ(forward.pixels().object[centre], 0);
  const SpecularView view = ComputeSpecularView(forward, {centre}, SpecularOptions{});
  const Mesh& mesh = forward.system().mesh();
  const std::vector<Eigen::Vector3d> uniform(mesh.elements.size(), Eigen::Vector3d::Constant(M_PI));
  std::vector<Eigen::Vector3d> ceiling(mesh.elements.size(), Eigen::Vector3d::Zero());
  for (size_t e = 0; e < mesh.elements.size(); ++e)
    if (mesh.elements[e].object == 1) ceiling[e] = Eigen::Vector3d::Constant(M_PI);
  const std::vector<double> alphas = {0.05, 0.3};
  const auto all = LobeRadiance(forward, view, uniform, alphas, 8, {0});
  const auto top = LobeRadiance(forward, view, ceiling, alphas, 8, {0});
  const Eigen::Vector3d v = view.view[0];  // the floor's normal is z: local = world
  for (size_t a = 0; a < alphas.size(); ++a) {
    const double albedo = WardAlbedo(v, alphas[a], alphas[a], 64);
    EXPECT_NEAR(all[a][0].x(), albedo, 0.03 * albedo) << "alpha " << alphas[a];
    EXPECT_NEAR(all[a][0].x(), all[a][0].z(), 1e-12);
  }
  EXPECT_NEAR(top[0][0].x(), all[0][0].x(), 0.01 * all[0][0].x());  // alpha 0.05: within the ceiling
  EXPECT_LT(top[1][0].x(), 0.9 * all[1][0].x());                    // alpha 0.3: walls too
  // No element lit: nothing.
  const std::vector<Eigen::Vector3d> dark(mesh.elements.size(), Eigen::Vector3d::Zero());
  EXPECT_EQ(LobeRadiance(forward, view, dark, alphas, 4, {0})[1][0], Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace lumiere
