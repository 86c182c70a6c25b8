#include "core/render/radiosity.h"

#include <gtest/gtest.h>

#include <cstdio>

#include "core/geometry/raycaster.h"
#include "core/geometry/test_shapes.h"
#include "core/io/obj_reader.h"

namespace lumiere {
namespace {

// The unit cube's six inner faces, facing in; the ceiling's material emits.
Scene UnitCube(double ke) {
  Warnings w;
  const std::string obj = "mtllib none.mtl" + kUnitCubeVertices + R"(o floor
f 1 2 3 4
o ceiling
usemtl lamp
f 5 8 7 6
usemtl wall
o wall_y0
f 1 5 6 2
o wall_x1
f 2 6 7 3
o wall_y1
f 3 7 8 4
o wall_x0
f 4 8 5 1
)";
  Scene scene = ParseObj(obj, "cube.obj", &w).scene;
  scene.materials[0].Ke = Eigen::Vector3d::Constant(ke);
  scene.materials[0].defined = true;
  return scene;
}

std::vector<double> FaceAverages(const RadiositySystem& system, const RadiositySolution& s) {
  std::vector<double> sum(6, 0), area(6, 0);
  for (int i = 0; i < system.size(); ++i) {
    const Element& e = system.mesh().elements[i];
    sum[e.object] += s.B[i].x() * e.area;
    area[e.object] += e.area;
  }
  for (int o = 0; o < 6; ++o) sum[o] /= area[o];
  return sum;
}

// Each closed-form test below runs for each form-factor method at its
// default setting.
class Radiosity : public ::testing::TestWithParam<FormFactorMethod> {
 protected:
  RadiosityOptions Options() const {
    RadiosityOptions options;
    options.method = GetParam();
    return options;
  }
};

// The 6-patch unit cube with the ceiling emitting E = 1, rho = 0.5:
// ceiling 1.090909, floor 0.181746, each wall 0.181836.
TEST_P(Radiosity, UnitCubeWithAnEmittingCeiling) {
  const Scene scene = UnitCube(1.0 / M_PI);  // radiance 1/pi: radiosity E = 1
  RadiosityOptions options = Options();
  options.mesh.element_size = 1.5;  // one element per triangle: two per face
  const RadiositySystem system(scene, options, nullptr);
  const auto s = system.Solve(scene, std::vector<Eigen::Vector3d>(6, Eigen::Vector3d::Constant(0.5)));
  const auto b = FaceAverages(system, s);
  std::printf("%s unit cube: ceiling %.6f floor %.6f walls %.6f %.6f %.6f %.6f\n",
              MethodName(GetParam()).c_str(), b[1], b[0], b[2], b[3], b[4], b[5]);
  EXPECT_NEAR(b[1], 1.090909, 1.090909 * 0.01);
  EXPECT_NEAR(b[0], 0.181746, 0.181746 * 0.01);
  for (int wall = 2; wall < 6; ++wall) EXPECT_NEAR(b[wall], 0.181836, 0.181836 * 0.01) << wall;
}

// The element count is known before any element is stored, and a mesh
// whose form factors pass the memory limit is refused (not allocated).
TEST(RadiosityLimits, ElementsCountedAndTheMemoryLimitHolds) {
  const Scene scene = UnitCube(0.0);
  MeshOptions mesh;
  mesh.element_size = 0.25;
  EXPECT_EQ(CountElements(scene, mesh), BuildMesh(scene, mesh).elements.size());
  EXPECT_EQ(CountElements(scene, mesh), 6u * 16);
  EXPECT_EQ(CountElements(scene, mesh, 10), 11u);  // stops once past the limit
  RadiosityOptions options;
  options.mesh.element_size = 0.01;  // 60,000 elements: 14 GB of form factors
  try {
    const RadiositySystem system(scene, options, nullptr);
    FAIL() << "no limit";
  } catch (const LimitError& e) {
    EXPECT_NE(std::string(e.what()).find("needs more than 32768 elements"), std::string::npos) << e.what();
  }
  options.max_memory_gib = 0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

TEST_P(Radiosity, RowSumsAreOneInAClosedRoomAndReciprocityHolds) {
  const Scene scene = UnitCube(0.0);
  RadiosityOptions options = Options();
  options.mesh.element_size = 0.5;
  const RayCaster caster(scene);
  const RadiositySystem system(scene, options, &caster);
  double worst_row = 0, worst_reciprocity = 0;
  for (int i = 0; i < system.size(); ++i) {
    double row = 0;
    for (int j = 0; j < system.size(); ++j) {
      row += system.F(i, j);
      const double ai = system.mesh().elements[i].area, aj = system.mesh().elements[j].area;
      const double fij = system.F(i, j), fji = system.F(j, i);
      if (fij > 1e-3)
        worst_reciprocity = std::max(worst_reciprocity, std::abs(ai * fij - aj * fji) / (ai * fij));
    }
    worst_row = std::max(worst_row, std::abs(row - 1));
  }
  std::printf("%s closed room: worst row-sum error %.5f, worst reciprocity error %.4f\n",
              MethodName(GetParam()).c_str(), worst_row, worst_reciprocity);
  EXPECT_LT(worst_row, 0.01);
  // The Z-buffer's point sampling costs it some reciprocity (9.2% measured).
  EXPECT_LT(worst_reciprocity, GetParam() == FormFactorMethod::kHemicube ? 0.10 : 0.05);
  RecordProperty("worst_row_sum_error", std::to_string(worst_row));
  RecordProperty("worst_reciprocity_error", std::to_string(worst_reciprocity));
}

TEST_P(Radiosity, FurnaceGivesEOverOneMinusRho) {
  Scene scene = UnitCube(0.0);
  for (Object& o : scene.objects)
    for (Polygon& p : o.polygons) p.material = 0;
  scene.materials[0].Ke = Eigen::Vector3d::Constant(1.0 / M_PI);  // E = 1 everywhere
  RadiosityOptions options = Options();
  options.mesh.element_size = 0.5;
  const RadiositySystem system(scene, options, nullptr);
  const auto s = system.Solve(scene, std::vector<Eigen::Vector3d>(6, Eigen::Vector3d::Constant(0.5)));
  for (const auto& b : s.B) EXPECT_NEAR(b.x(), 2.0, 2.0 * 0.01);
}

INSTANTIATE_TEST_SUITE_P(Methods, Radiosity,
                         ::testing::Values(FormFactorMethod::kRayCast, FormFactorMethod::kHemicube,
                                           FormFactorMethod::kABuffer),
                         [](const auto& param_info) { return MethodName(param_info.param); });

TEST(Radiosity, MethodNamesAndOptionsAreChecked) {
  for (const std::string name : {"raycast", "hemicube", "abuffer"})
    EXPECT_EQ(MethodName(ParseFormFactorMethod(name)), name);
  try {
    ParseFormFactorMethod("zbuffer");
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("raycast, hemicube or abuffer, got 'zbuffer'"), std::string::npos);
  }
  RadiosityOptions options;
  options.hemicube_cells = 33;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

// RadiosityOptions::far_factor: the pairs farther apart than 8 x the larger
// element's size take the differential form factor, each within 1% of the
// closed form (the issue's tolerance for a form-factor method; the error
// goes as (size / r)^2: 0.92% measured here at 8, 1.56% at 6, 3.2% at 4,
// 0.22% at 12), the others unchanged.
TEST(Radiosity, FarPairsTakeTheDifferentialFormFactorWithinItsBound) {
  const Scene scene = UnitCube(0.0);
  RadiosityOptions options;
  options.mesh.element_size = 0.1;
  const RadiositySystem exact(scene, options, nullptr);
  options.far_factor = 8;
  const RadiositySystem far(scene, options, nullptr);
  ASSERT_EQ(exact.size(), far.size());
  double worst = 0;
  size_t changed = 0, compared = 0;
  for (int i = 0; i < exact.size(); ++i)
    for (int j = 0; j < exact.size(); ++j) {
      const double a = exact.F(i, j), b = far.F(i, j);
      if (!(a > 0)) continue;
      ++compared;
      if (a != b) ++changed;
      worst = std::max(worst, std::abs(b - a) / a);
    }
  std::printf("far pairs: %zu of %zu changed, worst relative change %.4f\n", changed, compared, worst);
  EXPECT_GT(changed, compared / 10);
  EXPECT_LT(changed, compared);
  EXPECT_LE(worst, 0.01);
  options.far_factor = 0.5;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

TEST(Radiosity, ShootingConvergesToTheGatheringSolution) {
  const Scene scene = UnitCube(1.0 / M_PI);
  RadiosityOptions options;
  options.mesh.element_size = 0.5;
  const RadiositySystem system(scene, options, nullptr);
  const std::vector<Eigen::Vector3d> rho(6, Eigen::Vector3d(0.5, 0.3, 0.7));
  const auto gathered = system.Solve(scene, rho);
  const auto shot = system.Shoot(scene, rho, 1e-7, 100000);
  for (int i = 0; i < system.size(); ++i)
    EXPECT_TRUE(shot.B[i].isApprox(gathered.B[i], 1e-5))
        << i << ": " << shot.B[i].transpose() << " vs " << gathered.B[i].transpose() << " after "
        << shot.iterations;
  // Stopped early, it has shot less and says so.
  const auto partial = system.Shoot(scene, rho, 0.0, 3);
  EXPECT_EQ(partial.iterations, 3);
  EXPECT_LT(partial.B[0].x(), gathered.B[0].x());
}

TEST(Radiosity, CancelledByProgress) {
  const Scene scene = UnitCube(1.0);
  RadiosityOptions options;
  options.mesh.element_size = 0.1;
  EXPECT_THROW(RadiositySystem(scene, options, nullptr, [](double) { return false; }), std::runtime_error);
}

}  // namespace
}  // namespace lumiere
