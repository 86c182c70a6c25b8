// The hemicube (Z-buffer and A-buffer) against Howell's closed forms (values
// as the method gives them), its edge tables, and the aliasing goal's test.
#include "core/render/hemicube.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <bit>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/base/test_loops.h"
#include "core/render/form_factor.h"
#include "core/render/radiosity.h"

namespace lumiere {
namespace {

// A convex loop as hemicube polygons: itself when it has at most 8 corners,
// else convex pieces fanned from its first corner.
struct Polygons {
  std::vector<std::vector<Eigen::Vector3d>> pieces;
  std::vector<HemicubePolygon> list;
};
Polygons AsPolygons(const Loop& loop, int id) {
  Polygons p;
  if (loop.size() <= 8) {
    p.list.push_back({loop.data(), int(loop.size()), id});
    return p;
  }
  // Convex pieces of up to 8 corners: the first corner and 7 consecutive ones.
  for (size_t k = 1; k + 1 < loop.size(); k += 6) {
    std::vector<Eigen::Vector3d> piece = {loop[0]};
    for (size_t m = k; m < std::min(loop.size(), k + 7); ++m) piece.push_back(loop[m]);
    p.pieces.push_back(piece);
  }
  for (const auto& piece : p.pieces) p.list.push_back({piece.data(), int(piece.size()), id});
  return p;
}

// F(receiver -> emitter) by hemicubes over receiver points, weighted as
// PolygonToPolygonFormFactor does (an n x n grid on a parallelogram, n^2
// stratified points per triangle otherwise).
double HemicubePatch(const Loop& receiver, const Loop& emitter, int n, int cells, HemicubeBuffer buffer) {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < receiver.size(); ++i)
    normal += receiver[i].cross(receiver[(i + 1) % receiver.size()]);
  normal.normalize();
  Hemicube hemicube(cells, buffer);
  const Polygons target = AsPolygons(emitter, 0);
  double f = 0;
  if (receiver.size() == 4) {
    const Eigen::Vector3d u = receiver[1] - receiver[0], v = receiver[3] - receiver[0];
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        hemicube.Accumulate(receiver[0] + (i + 0.5) / n * u + (j + 0.5) / n * v, normal, target.list,
                            1.0 / (n * n), &f);
    return f;
  }
  double area = 0;
  for (size_t k = 1; k + 1 < receiver.size(); ++k) {
    const std::array<Eigen::Vector3d, 3> tri = {receiver[0], receiver[k], receiver[k + 1]};
    const double a = 0.5 * (tri[1] - tri[0]).cross(tri[2] - tri[0]).norm();
    const auto points = TrianglePoints(tri, n);
    for (const auto& p : points) hemicube.Accumulate(p, normal, target.list, a / points.size(), &f);
    area += a;
  }
  return f / area;
}

constexpr double kRelative = 0.01;
constexpr int kPatchSamples = 16;
const int kDefaultCells = RadiosityOptions{}.hemicube_cells;

class HemicubeClosedForms : public ::testing::TestWithParam<HemicubeBuffer> {};

TEST_P(HemicubeClosedForms, PointUnderTheCentreOfAUnitSquare) {
  const Loop square = {{-0.5, -0.5, 1}, {-0.5, 0.5, 1}, {0.5, 0.5, 1}, {0.5, -0.5, 1}};  // faces -z
  Hemicube hemicube(kDefaultCells, GetParam());
  double f = 0;
  hemicube.Accumulate({0, 0, 0}, {0, 0, 1}, AsPolygons(square, 0).list, 1.0, &f);
  std::printf("point under unit square: %.6f (0.239456)\n", f);
  EXPECT_NEAR(f, 0.239456, 0.239456 * kRelative);
}

TEST_P(HemicubeClosedForms, EqualParallelUnitSquaresAtUnitDistance) {
  const double f = HemicubePatch(Rectangle(1, 1, 0, false), Rectangle(1, 1, 1, true), kPatchSamples,
                                 kDefaultCells, GetParam());
  std::printf("parallel unit squares: %.6f (0.199825)\n", f);
  EXPECT_NEAR(f, 0.199825, 0.199825 * kRelative);
}

TEST_P(HemicubeClosedForms, ParallelPlatesOneByOneAndAHalfHalfApart) {
  const double f = HemicubePatch(Rectangle(1, 1.5, 0, false), Rectangle(1, 1.5, 0.5, true), kPatchSamples,
                                 kDefaultCells, GetParam());
  std::printf("1 x 1.5 plates 0.5 apart: %.6f (0.475576)\n", f);
  EXPECT_NEAR(f, 0.475576, 0.475576 * kRelative);
}

TEST_P(HemicubeClosedForms, PerpendicularUnitSquaresSharingAnEdge) {
  const Loop wall = {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}};  // x = 0, faces +x
  const double f = HemicubePatch(Rectangle(1, 1, 0, false), wall, kPatchSamples, kDefaultCells, GetParam());
  std::printf("perpendicular unit squares: %.6f (0.200044)\n", f);
  EXPECT_NEAR(f, 0.200044, 0.200044 * kRelative);
}

TEST_P(HemicubeClosedForms, CoaxialDiscsOfRadiusEqualToTheirDistance) {
  const double f =
      HemicubePatch(Disc(1, 0, 128, false), Disc(1, 1, 128, true), kPatchSamples, kDefaultCells, GetParam());
  std::printf("coaxial discs: %.6f (0.381966)\n", f);
  EXPECT_NEAR(f, 0.381966, 0.381966 * kRelative);
}

TEST_P(HemicubeClosedForms, DeltaFormFactorsSumToOne) {
  for (int cells : {16, 32, 64, 128, 256}) {
    const double sum = Hemicube(cells, GetParam()).DeltaSum();
    std::printf("delta form factor sum at %d cells: %.6f\n", cells, sum);
    EXPECT_NEAR(sum, 1.0, 4.0 / (cells * cells)) << cells;
  }
}

TEST_P(HemicubeClosedForms, NearerPolygonHidesTheFartherOne) {
  // A unit square at height 1 under a smaller one at height 0.5 that covers
  // its centre (edges on cell boundaries for R a multiple of 8): the far one
  // keeps its form factor minus the near one's view.
  const Loop far = {{-0.5, -0.5, 1}, {-0.5, 0.5, 1}, {0.5, 0.5, 1}, {0.5, -0.5, 1}};
  const Loop near = {{-0.125, -0.125, 0.5}, {-0.125, 0.125, 0.5}, {0.125, 0.125, 0.5}, {0.125, -0.125, 0.5}};
  std::vector<HemicubePolygon> both = {{far.data(), 4, 0}, {near.data(), 4, 1}};
  Hemicube hemicube(kDefaultCells, GetParam());
  double f[2] = {0, 0};
  hemicube.Accumulate({0, 0, 0}, {0, 0, 1}, both, 1.0, f);
  const double f_far = PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, far);
  const double f_near = PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, near);
  EXPECT_NEAR(f[1], f_near, 0.02 * f_near);
  EXPECT_NEAR(f[0], f_far - f_near, 0.02 * (f_far - f_near));
  // Seen from behind, a polygon occludes but receives nothing.
  const Loop back(near.rbegin(), near.rend());
  both[1] = {back.data(), 4, 1};
  f[0] = f[1] = 0;
  hemicube.Accumulate({0, 0, 0}, {0, 0, 1}, both, 1.0, f);
  EXPECT_EQ(f[1], 0.0);
  EXPECT_NEAR(f[0], f_far - f_near, 0.02 * (f_far - f_near));
}

INSTANTIATE_TEST_SUITE_P(Buffers, HemicubeClosedForms,
                         ::testing::Values(HemicubeBuffer::kZBuffer, HemicubeBuffer::kABuffer),
                         [](const auto& param_info) {
                           return param_info.param == HemicubeBuffer::kZBuffer ? "ZBuffer" : "ABuffer";
                         });

TEST(EdgeTable, HalfPlanesAndPartitions) {
  // Entry at the middle of the bottom side (4), exit at the middle of the
  // top (20): the left half of the cell lies on the left of the upward line.
  uint64_t left_half = 0;
  for (int sy = 0; sy < 8; ++sy)
    for (int sx = 0; sx < 4; ++sx) left_half |= uint64_t(1) << (8 * sy + sx);
  EXPECT_EQ(EdgeMask(4, 20), left_half);
  EXPECT_EQ(EdgeMask(20, 4), ~left_half);
  // The two directions of every line partition the cell.
  for (int e = 0; e < 32; ++e)
    for (int x = 0; x < 32; ++x)
      if (e != x) {
        EXPECT_EQ(EdgeMask(e, x) ^ EdgeMask(x, e), ~uint64_t(0)) << e << " " << x;
      }
  // The diagonal from (0, 0) to (1, 1): 28 sub-cells strictly above, and the
  // 8 on it go to one side.
  EXPECT_EQ(std::popcount(EdgeMask(0, 16)), 36);
  EXPECT_THROW(EdgeMask(32, 0), std::out_of_range);
  EXPECT_EQ(BoundaryPosition({0.5, 0.0}), 4);
  EXPECT_EQ(BoundaryPosition({1.0, 0.25}), 10);
  EXPECT_EQ(BoundaryPosition({0.0, 0.01}), 0);
}

TEST(EdgeTable, CoverageOfPolygonsWithVerticesInsideTheCell) {
  // Exact area against the mask's count: within a sub-cell row per edge.
  const std::vector<std::vector<Eigen::Vector2d>> cases = {
      {{0.2, 0.1}, {0.9, 0.3}, {0.4, 0.8}},                      // a triangle inside
      {{-1, -1}, {2, -1}, {2, 2}, {-1, 2}},                      // covering: full
      {{0.25, 0.25}, {0.75, 0.25}, {0.75, 0.75}, {0.25, 0.75}},  // a centred square: 16 sub-cells
      {{0.5, -1}, {3, 0.5}, {0.5, 3}},                           // a vertex outside, two edges crossing
  };
  const std::vector<double> area = {0.5 * std::abs((0.9 - 0.2) * (0.8 - 0.1) - (0.3 - 0.1) * (0.4 - 0.2)),
                                    1.0, 0.25, -1};
  EXPECT_EQ(CoverageMask(cases[1].data(), 4), ~uint64_t(0));
  EXPECT_EQ(std::popcount(CoverageMask(cases[2].data(), 4)), 16);
  EXPECT_NEAR(std::popcount(CoverageMask(cases[0].data(), 3)) / 64.0, area[0], 3 * 0.125 * 0.5);
  // Clockwise gives the same mask.
  std::vector<Eigen::Vector2d> reversed(cases[0].rbegin(), cases[0].rend());
  EXPECT_EQ(CoverageMask(reversed.data(), 3), CoverageMask(cases[0].data(), 3));
  EXPECT_GT(std::popcount(CoverageMask(cases[3].data(), 3)), 0);
}

// The aliasing goal's test: a 0.1 x 0.1 square, parallel, at distance 1 above
// the receiving point, its centre placed at 100 random points (fixed seed) of
// one top cell (the cell [0, 2/R]^2 next to the centre); relative error
// against the exact point-to-polygon form factor.
struct AliasingError {
  double mean = 0, max = 0;
};
AliasingError Aliasing(int cells, HemicubeBuffer buffer) {
  std::mt19937 random(5);
  std::uniform_real_distribution<double> within(0.0, 2.0 / cells);
  Hemicube hemicube(cells, buffer);
  AliasingError e;
  for (int k = 0; k < 100; ++k) {
    const double cx = within(random), cy = within(random), h = 0.05;
    const Loop square = {{cx - h, cy - h, 1}, {cx - h, cy + h, 1}, {cx + h, cy + h, 1}, {cx + h, cy - h, 1}};
    const double exact = PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, square);
    double f = 0;
    hemicube.Accumulate({0, 0, 0}, {0, 0, 1}, {{square.data(), 4, 0}}, 1.0, &f);
    const double error = std::abs(f - exact) / exact;
    e.mean += error / 100;
    e.max = std::max(e.max, error);
  }
  return e;
}

TEST(HemicubeAliasing, ABufferRemovesTheZBuffersAliasing) {
  const Loop centred = {{-0.05, -0.05, 1}, {-0.05, 0.05, 1}, {0.05, 0.05, 1}, {0.05, -0.05, 1}};
  EXPECT_NEAR(PointToPolygonFormFactor({0, 0, 0}, {0, 0, 1}, centred), 0.003173, 5e-7);
  const AliasingError z32 = Aliasing(32, HemicubeBuffer::kZBuffer),
                      a32 = Aliasing(32, HemicubeBuffer::kABuffer),
                      a64 = Aliasing(64, HemicubeBuffer::kABuffer),
                      z64 = Aliasing(64, HemicubeBuffer::kZBuffer);
  std::printf(
      "aliasing, mean / max relative error: Z-buffer 32 cells %.1f%% / %.1f%%, A-buffer 32 cells "
      "%.1f%% / %.1f%%; Z-buffer 64 cells %.1f%% / %.1f%%, A-buffer 64 cells %.1f%% / %.1f%%\n",
      100 * z32.mean, 100 * z32.max, 100 * a32.mean, 100 * a32.max, 100 * z64.mean, 100 * z64.max,
      100 * a64.mean, 100 * a64.max);
  RecordProperty("zbuffer32_mean", std::to_string(z32.mean));
  RecordProperty("abuffer32_mean", std::to_string(a32.mean));
  RecordProperty("abuffer64_mean", std::to_string(a64.mean));
  EXPECT_GT(z32.mean, 0.2);  // the aliasing the A-buffer removes
  EXPECT_LE(a32.mean, 0.05);
  EXPECT_LE(a32.max, 0.15);
  EXPECT_LE(a64.mean, 0.025);
}

}  // namespace
}  // namespace lumiere
