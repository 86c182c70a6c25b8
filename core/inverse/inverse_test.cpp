// CheckPaper (core/inverse/inverse.h): the tags' black and white paper as a test of
// the radiometric chain, on pictures made here with a known answer.
#include "core/inverse/inverse.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/io/obj_reader.h"

namespace lumiere {
namespace {

constexpr double kWhite = 0.8, kBlack = 0.05;

// `white` + `black` paper pixels under irradiance H (varying from pixel to
// pixel, as across a tag), photographed at exposure `scale`; the black
// cells' values times `black_gain` (what a wrong response curve does to
// dark codes), plus Gaussian noise of `sigma`.
struct PaperScene {
  DiffuseRecovery diffuse;
  PhotometricReference paper;
};
PaperScene MakePaper(size_t white, size_t black, double scale, double black_gain, double sigma = 0) {
  PaperScene out;
  const size_t n = white + black;
  out.diffuse.radiance = Image(int(n), 1, 3);
  out.diffuse.final.pixel_irradiance.resize(n);
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);
  for (size_t k = 0; k < n; ++k) {
    const bool is_white = k < white;
    const double albedo = is_white ? kWhite : kBlack;
    const Eigen::Vector3f H(float(2 + k % 7), float(2.5 + k % 5), float(3 + k % 3));
    out.diffuse.final.pixel_irradiance[k] = H;
    for (int c = 0; c < 3; ++c) {
      double v = scale * albedo * H[c] / M_PI * (is_white ? 1.0 : black_gain);
      if (sigma > 0) v += noise(random);
      out.diffuse.radiance.pixels[3 * k + c] = float(v);
    }
    out.paper.pixels.push_back(k);
    out.paper.albedo.push_back(albedo);
    out.paper.tag.push_back(0);
  }
  return out;
}

TEST(CheckPaper, AgreeingCellsPassWhateverTheExposure) {
  for (double scale : {0.3, 1.0, 40.0}) {
    const PaperScene s = MakePaper(400, 400, scale, 1.0);
    const PaperCheck check = CheckPaper(s.diffuse, s.paper, 64);
    ASSERT_TRUE(check.measured);
    EXPECT_NEAR(check.white_scale, scale, 1e-5 * scale);
    EXPECT_NEAR(check.ratio, 1.0, 1e-5);
    EXPECT_LT(check.Error(), 1e-6);
    EXPECT_EQ(check.white_pixels, 400u);
    EXPECT_EQ(check.black_pixels, 400u);
    EXPECT_DOUBLE_EQ(check.white_albedo, kWhite);
    EXPECT_DOUBLE_EQ(check.black_albedo, kBlack);
  }
}

TEST(CheckPaper, BlackCellsOffByFortyPercentAreAnRdErrorOfTwoHundredths) {
  // Error = black albedo x |ratio - 1| = 0.05 x 0.4: the rd goal.
  const PaperScene s = MakePaper(300, 500, 2.0, 1.4);
  const PaperCheck check = CheckPaper(s.diffuse, s.paper, 64);
  ASSERT_TRUE(check.measured);
  EXPECT_NEAR(check.ratio, 1.4, 1e-5);
  EXPECT_NEAR(check.Error(), 0.02, 1e-6);
  const PaperScene dark = MakePaper(300, 500, 2.0, 0.7);
  EXPECT_NEAR(CheckPaper(dark.diffuse, dark.paper, 64).Error(), 0.015, 1e-6);
}

TEST(CheckPaper, StandardErrorFollowsTheNoise) {
  // With noise sigma on every channel, the black scale's standard error is
  // sigma / sqrt(sum p^2), p = albedo S (least squares), relative to the white
  // scale: the estimate must match that closed form, and the ratio must stay
  // within a few of it.
  const double sigma = 0.002, scale = 1.0;
  const PaperScene s = MakePaper(2000, 2000, scale, 1.0, sigma);
  const PaperCheck check = CheckPaper(s.diffuse, s.paper, 64);
  ASSERT_TRUE(check.measured);
  double pp = 0;
  for (size_t k = 2000; k < 4000; ++k)
    for (int c = 0; c < 3; ++c) {
      const double p = kBlack * s.diffuse.final.pixel_irradiance[k][c] / M_PI;
      pp += p * p;
    }
  const double expected = sigma / std::sqrt(pp) / scale;
  EXPECT_NEAR(check.ratio_stderr, expected, 0.1 * expected);
  EXPECT_LT(std::abs(check.ratio - 1), 4 * expected);
}

TEST(CheckPaper, NotMeasuredWithoutEnoughOfBothCells) {
  const PaperScene few = MakePaper(400, 20, 1.0, 1.5);
  PaperCheck check = CheckPaper(few.diffuse, few.paper, 64);
  EXPECT_FALSE(check.measured);
  EXPECT_EQ(check.Error(), 0.0);
  EXPECT_EQ(check.black_pixels, 20u);

  PaperScene white_only = MakePaper(400, 0, 1.0, 1.0);
  EXPECT_FALSE(CheckPaper(white_only.diffuse, white_only.paper, 64).measured);

  // An emitter as the reference is no paper: nothing to check.
  PaperScene emitter = MakePaper(400, 400, 1.0, 1.5);
  emitter.paper.emission.assign(emitter.paper.pixels.size(), Eigen::Vector3d::Ones());
  EXPECT_FALSE(CheckPaper(emitter.diffuse, emitter.paper, 64).measured);

  EXPECT_FALSE(CheckPaper(emitter.diffuse, PhotometricReference{}, 64).measured);
}

TEST(CheckPaper, UnlitPaperIsNotMeasured) {
  PaperScene s = MakePaper(400, 400, 1.0, 1.0);
  for (Eigen::Vector3f& H : s.diffuse.final.pixel_irradiance) H.setZero();
  EXPECT_FALSE(CheckPaper(s.diffuse, s.paper, 64).measured);
}

}  // namespace
}  // namespace lumiere

// ---------------------------------------------------------------------------
// The joint diffuse solver (DiffuseSolver::kJoint) and the radiosity
// derivatives it uses (ForwardModel::Derivatives).

namespace lumiere {
namespace {

// The unit cube's six inner faces, facing in, two triangles each (element
// size 1.5): the floor, the ceiling and four walls, each its own object.
// `lamp`: the ceiling emits radiance 1 / pi (radiosity 1); `glow`: every
// face does (a furnace).
Scene Cube(bool furnace) {
  Warnings w;
  const std::string faces = furnace ? "usemtl lamp\n" : "";
  const std::string obj =
      "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n" + faces +
      "o floor\nf 1 2 3 4\no ceiling\nusemtl lamp\nf 5 8 7 6\n" + (furnace ? "" : "usemtl wall\n") +
      "o wall_y0\nf 1 5 6 2\no wall_x1\nf 2 6 7 3\no wall_y1\nf 3 7 8 4\no wall_x0\nf 4 8 5 1\n";
  Scene scene = ParseObj(obj, "cube.obj", &w).scene;
  scene.materials[0].Ke = Eigen::Vector3d::Constant(1.0 / M_PI);
  scene.materials[0].defined = true;
  return scene;
}

ForwardOptions CubeOptions() {
  ForwardOptions o;
  o.radiosity.mesh.element_size = 1.5;
  return o;
}

// A 48 x 48 camera just under the ceiling's centre looking down, 100 degrees
// across: the floor and the four walls in view.
Camera CubeCamera() {
  Camera camera;
  camera.width = camera.height = 48;
  camera.fx = camera.fy = 20;
  camera.cx = camera.cy = 23.5;
  return camera;
}
Rigid3d CubeView() { return CamFromWorldLookingAt({0.5, 0.5, 0.95}, {0.5, 0.5, 0}, {0, 1, 0}); }

// In a furnace (every face emits E = 1, rho = 0.5 everywhere) B = E / (1 - rho)
// and the indirect irradiance is B - E: with every object in one group, its
// derivative is E / (1 - rho)^2 = 4. With the form factors' row sums f in
// [f_min, f_max] (they are not exactly 1), B, H = F B, dB = (I - rho F)^-1 H
// and F dB are bounded by the same expressions in f_min and f_max (F >= 0,
// so each is monotone in the row sums): f^2 / (1 - rho f)^2.
TEST(RadiosityDerivatives, FurnaceClosedForm) {
  const Scene scene = Cube(true);
  const ForwardModel forward(scene, nullptr, CubeCamera(), CubeView(), CubeOptions());
  const RadiositySystem& system = forward.system();
  double f_min = 1e9, f_max = 0;
  for (int i = 0; i < system.size(); ++i) {
    double f = 0;
    for (int j = 0; j < system.size(); ++j) f += system.F(i, j);
    f_min = std::min(f_min, f), f_max = std::max(f_max, f);
  }
  ASSERT_GT(f_min, 0.98);  // the bound is a test only where it is narrow
  ASSERT_LT(f_max, 1.02);
  const double rho = 0.5;
  const std::vector<Eigen::Vector3d> rhos(6, Eigen::Vector3d::Constant(rho));
  const ForwardResult at = forward.Render(rhos, forward.SceneKe());
  const IndirectDerivatives d = forward.Derivatives(rhos, at.radiosity, {{0, 1, 2, 3, 4, 5}}, 1e-9);
  auto bound = [&](double f) { return f * f / ((1 - rho * f) * (1 - rho * f)); };
  const double slack = 1e-6;  // the Gauss-Seidel tolerances (1e-7 and 1e-9, relative)
  std::printf("furnace: row sums %.4f..%.4f, d(indirect)/drho within %.4f..%.4f (closed form 4)\n", f_min,
              f_max, bound(f_min), bound(f_max));
  ASSERT_EQ(d.vertex.size(), size_t(system.mesh().vertex_count));
  for (const Eigen::Vector3d& v : d.vertex)
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(v[c], bound(f_min) * (1 - slack));
      EXPECT_LE(v[c], bound(f_max) * (1 + slack));
    }
}

// Against central finite differences of Render's indirect light, one group
// per object, in the cube lit by its ceiling. Each render's Gauss-Seidel
// stops at 1e-7 of the largest B (about 1.1 here), so over 2h = 0.02 the
// difference carries at most 1e-5 of noise; its truncation is h^2 / 6 x the
// third derivative, about 1e-4 of the value for h = 0.01 (B is rational in
// rho with poles beyond rho = 1 / rho_other): 1e-3 of the largest derivative
// covers both.
TEST(RadiosityDerivatives, MatchFiniteDifferencesPerObject) {
  const Scene scene = Cube(false);
  const ForwardModel forward(scene, nullptr, CubeCamera(), CubeView(), CubeOptions());
  const std::vector<Eigen::Vector3d> rho = {{0.3, 0.5, 0.7}, {0.5, 0.5, 0.5}, {0.6, 0.4, 0.2},
                                            {0.8, 0.8, 0.8}, {0.2, 0.3, 0.4}, {0.7, 0.1, 0.5}};
  const auto Ke = forward.SceneKe();
  const ForwardResult at = forward.Render(rho, Ke);
  std::vector<std::vector<int>> groups;
  for (int o = 0; o < 6; ++o) groups.push_back({o});
  const IndirectDerivatives d = forward.Derivatives(rho, at.radiosity, groups, 1e-9);
  const double h = 0.01;
  for (int k = 0; k < 6; ++k) {
    auto plus = rho, minus = rho;
    plus[k] += Eigen::Vector3d::Constant(h), minus[k] -= Eigen::Vector3d::Constant(h);
    const auto up = forward.Render(plus, Ke).indirect_vertex,
               down = forward.Render(minus, Ke).indirect_vertex;
    double largest = 0;
    for (size_t v = 0; v < up.size(); ++v)
      largest = std::max(largest, d.vertex[v * 6 + k].cwiseAbs().maxCoeff());
    ASSERT_GT(largest, 0.01) << "object " << k;
    for (size_t v = 0; v < up.size(); ++v) {
      const Eigen::Vector3d fd = (up[v] - down[v]) / (2 * h);
      EXPECT_LT((fd - d.vertex[v * 6 + k]).cwiseAbs().maxCoeff(), 1e-3 * largest)
          << "object " << k << " vertex " << v;
    }
  }
}

// A photo rendered by the same forward model from known reflectances: its
// least-squares conditions hold exactly there, so both solvers must come
// back to them. The lamp (the ceiling) is held at its reflectance (an
// emitter otherwise reflects with the observed objects' mean). The loop stops when no rd moves by more than
// the tolerance (1e-4); Newton's last step is far smaller than the one before, the iteration's shrinks by its
// contraction (under 0.5 here), so either is within 2 x 1e-4 of its fixed point: 5e-4 leaves room.
const std::vector<Eigen::Vector3d> kCubeTruth = {{0.3, 0.5, 0.7}, {0.5, 0.5, 0.5}, {0.6, 0.4, 0.2},
                                                 {0.8, 0.8, 0.8}, {0.2, 0.3, 0.4}, {0.7, 0.1, 0.5}};
constexpr double kCubeTolerance = 5e-4;

struct CubeRecovery {
  Scene scene = Cube(false);
  ForwardModel forward{scene, nullptr, CubeCamera(), CubeView(), CubeOptions()};
  Image photo = forward.Render(kCubeTruth, forward.SceneKe()).image;
  std::vector<uint8_t> usable = std::vector<uint8_t>(forward.pixels().object.size(), 1);
  DiffuseConstraints held = [] {
    DiffuseConstraints c;
    c.held.resize(6);
    c.held[1] = kCubeTruth[1];
    return c;
  }();
  // Object o's pixels made unusable: it becomes unobserved.
  void Unsee(int o) {
    const PixelGeometry& g = forward.pixels();
    for (size_t i = 0; i < g.object.size(); ++i)
      if (g.object[i] == o) usable[i] = 0;
  }
  DiffuseRecoveryOptions Options(DiffuseSolver solver) const {
    DiffuseRecoveryOptions o;
    o.solver = solver;
    o.min_pixels = 16;
    return o;
  }
};

// The truth with a grey floor (one albedo for all channels), and the floor's
// pixels as a reference of that albedo (as the tags' paper is).
const std::vector<Eigen::Vector3d> kGreyFloorTruth = [] {
  auto t = kCubeTruth;
  t[0] = Eigen::Vector3d::Constant(t[0].mean());
  return t;
}();
PhotometricReference FloorReference(const PixelGeometry& g) {
  PhotometricReference reference;
  for (size_t i = 0; i < g.object.size(); ++i)
    if (g.object[i] == 0 && g.element[i] >= 0 && g.front[i]) {
      reference.pixels.push_back(i);
      reference.albedo.push_back(kGreyFloorTruth[0].x());
      reference.tag.push_back(0);
    }
  return reference;
}

TEST(JointDiffuse, RecoversKnownReflectancesInTheCubeInFewerPasses) {
  const CubeRecovery cube;
  const auto iterate = RecoverDiffuse(cube.forward, cube.photo, cube.usable,
                                      cube.Options(DiffuseSolver::kIterate), nullptr, {}, &cube.held);
  const auto joint = RecoverDiffuse(cube.forward, cube.photo, cube.usable,
                                    cube.Options(DiffuseSolver::kJoint), nullptr, {}, &cube.held);
  std::printf(
      "cube: iterate %d passes (%d solves), joint %d passes (%d solves + %d derivative right-hand sides)\n",
      iterate.iterations, iterate.solves, joint.iterations, joint.solves, joint.derivative_solves);
  EXPECT_EQ(joint.joint_fallbacks, 0);
  for (int o : {0, 2, 3, 4, 5}) {
    ASSERT_EQ(joint.objects[o].role, ObjectRole::kDiffuse) << o;
    EXPECT_LT((joint.objects[o].rd - kCubeTruth[o]).cwiseAbs().maxCoeff(), kCubeTolerance) << o;
    EXPECT_LT((iterate.objects[o].rd - kCubeTruth[o]).cwiseAbs().maxCoeff(), kCubeTolerance) << o;
  }
  EXPECT_LT(joint.iterations, iterate.iterations);
}

// The exposure unknown: the photo times 3.7, the floor's pixels a reference
// of known albedo (as the tags' paper is). The scale couples the channels
// and every object's condition; Newton takes its derivatives.
TEST(JointDiffuse, FitsThePhotometricScaleWithTheReflectances) {
  CubeRecovery cube;
  const double exposure = 3.7;
  const PhotometricReference reference = FloorReference(cube.forward.pixels());
  const std::vector<Eigen::Vector3d>& truth = kGreyFloorTruth;
  cube.photo = cube.forward.Render(truth, cube.forward.SceneKe()).image;
  for (float& v : cube.photo.pixels) v *= float(exposure);
  const auto joint = RecoverDiffuse(cube.forward, cube.photo, cube.usable,
                                    cube.Options(DiffuseSolver::kJoint), &reference, {}, &cube.held);
  EXPECT_EQ(joint.joint_fallbacks, 0);
  EXPECT_NEAR(joint.scale, exposure, exposure * kCubeTolerance);
  for (int o : {0, 2, 3, 4, 5})
    EXPECT_LT((joint.objects[o].rd - truth[o]).cwiseAbs().maxCoeff(), kCubeTolerance) << o;
}

// The exposure known and one wall unseen (its pixels unusable): the floor's
// pixels as the paper of known albedo fix the unseen wall's rd, an unknown
// of the Newton step beside the observed ones.
TEST(JointDiffuse, FitsTheUnobservedWallToThePaper) {
  CubeRecovery cube;
  cube.Unsee(5);
  const PhotometricReference paper = FloorReference(cube.forward.pixels());
  const std::vector<Eigen::Vector3d>& truth = kGreyFloorTruth;
  cube.photo = cube.forward.Render(truth, cube.forward.SceneKe()).image;
  const auto iterate = RecoverDiffuse(cube.forward, cube.photo, cube.usable,
                                      cube.Options(DiffuseSolver::kIterate), nullptr, {}, &cube.held, &paper);
  const auto joint = RecoverDiffuse(cube.forward, cube.photo, cube.usable,
                                    cube.Options(DiffuseSolver::kJoint), nullptr, {}, &cube.held, &paper);
  std::printf(
      "cube, wall unseen: iterate %d passes (%d solves), joint %d passes (%d solves + %d derivative)\n",
      iterate.iterations, iterate.solves, joint.iterations, joint.solves, joint.derivative_solves);
  ASSERT_EQ(joint.objects[5].role, ObjectRole::kUnobserved);
  EXPECT_EQ(joint.joint_fallbacks, 0);
  EXPECT_LT((joint.rho[5] - truth[5]).cwiseAbs().maxCoeff(), 2 * kCubeTolerance) << joint.rho[5].transpose();
  for (int o : {0, 2, 3, 4})
    EXPECT_LT((joint.objects[o].rd - truth[o]).cwiseAbs().maxCoeff(), kCubeTolerance) << o;
}

// The exposure unknown and one wall unseen: the paper then sets the scale
// and cannot also fix the wall, which takes the observed objects' mean rd.
// The photo is rendered with the wall at the mean of the others' truth, so
// the joint solver, which keeps the wall at the mean of its solution (a row
// of its Newton step), recovers every rd; the iteration keeps the first
// pass's mean (the cube's faces have one area: a plain mean).
TEST(JointDiffuse, KeepsTheUnobservedWallAtTheObservedMean) {
  CubeRecovery cube;
  cube.Unsee(5);
  const PhotometricReference reference = FloorReference(cube.forward.pixels());
  std::vector<Eigen::Vector3d> truth = kGreyFloorTruth;
  truth[5] = (truth[0] + truth[2] + truth[3] + truth[4]) / 4;
  const double exposure = 3.7;
  cube.photo = cube.forward.Render(truth, cube.forward.SceneKe()).image;
  for (float& v : cube.photo.pixels) v *= float(exposure);
  const auto joint = RecoverDiffuse(cube.forward, cube.photo, cube.usable,
                                    cube.Options(DiffuseSolver::kJoint), &reference, {}, &cube.held);
  const auto iterate = RecoverDiffuse(cube.forward, cube.photo, cube.usable,
                                      cube.Options(DiffuseSolver::kIterate), &reference, {}, &cube.held);
  ASSERT_EQ(joint.objects[5].role, ObjectRole::kUnobserved);
  EXPECT_EQ(joint.joint_fallbacks, 0);
  const Eigen::Vector3d mean = (joint.rho[0] + joint.rho[2] + joint.rho[3] + joint.rho[4]) / 4;
  EXPECT_LT((joint.rho[5] - mean).cwiseAbs().maxCoeff(), 1e-6) << joint.rho[5].transpose();
  EXPECT_NEAR(joint.scale, exposure, exposure * kCubeTolerance);
  for (int o : {0, 2, 3, 4})
    EXPECT_LT((joint.objects[o].rd - truth[o]).cwiseAbs().maxCoeff(), kCubeTolerance) << o;
  const Eigen::Vector3d iterate_mean =
      (iterate.rho[0] + iterate.rho[2] + iterate.rho[3] + iterate.rho[4]) / 4;
  std::printf(
      "cube, wall unseen, exposure unknown: the wall %.4f from the observed mean (iterate), %.2g (joint)\n",
      (iterate.rho[5] - iterate_mean).cwiseAbs().maxCoeff(), (joint.rho[5] - mean).cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace lumiere
