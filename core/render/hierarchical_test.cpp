#include "core/render/hierarchical.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "core/geometry/raycaster.h"
#include "core/io/obj_reader.h"
#include "core/render/synthetic.h"

namespace lumiere {
namespace {

// OBJ text of an axis-aligned box's six faces from lo to hi, each its own
// object `prefix` + x0/x1/y0/y1/z0/z1 (the face at the low or high end of
// that axis), facing into the box (a room) or out of it (a block). The z1
// face takes material `top`, the others `rest`. `base`: vertices so far.
std::string BoxObj(const std::string& prefix, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                   bool inward, const std::string& top, const std::string& rest, int* base) {
  std::string obj;
  for (int a = 0; a < 3; ++a)
    for (int side = 0; side < 2; ++side) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      // Counter-clockwise about +axis a (e_b x e_c = e_a).
      std::vector<Eigen::Vector3d> loop(4, side ? hi : lo);
      const double corner[4][2] = {{lo[b], lo[c]}, {hi[b], lo[c]}, {hi[b], hi[c]}, {lo[b], hi[c]}};
      for (int k = 0; k < 4; ++k) loop[k][b] = corner[k][0], loop[k][c] = corner[k][1];
      // Out of the box is +a at the high face; a room faces the other way.
      if ((side == 1) == inward) std::swap(loop[1], loop[3]);
      std::string name = prefix;
      name += "xyz"[a];
      name += char('0' + side);
      obj += "o " + name + "\nusemtl " + (a == 2 && side ? top : rest) + "\n";
      for (const auto& v : loop)
        obj +=
            "v " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
      obj += "f";
      for (int k = 1; k <= 4; ++k)
        obj.append(" ").append(std::to_string(*base + k));  // not " " + s: GCC 12's -Wrestrict false positive
      obj += "\n";
      *base += 4;
    }
  return obj;
}

Scene Parse(const std::string& obj, const std::string& lamp, double ke) {
  Warnings w;
  Scene scene = ParseObj(obj, "test.obj", &w).scene;
  Material& m = scene.materials[*scene.FindMaterial(lamp)];
  m.Ke = Eigen::Vector3d::Constant(ke);
  m.defined = true;
  return scene;
}

// The unit cube seen from inside, its ceiling (z1) emitting radiosity E.
Scene UnitCube(double E) {
  int base = 0;
  return Parse(BoxObj("", {0, 0, 0}, {1, 1, 1}, true, "lamp", "wall", &base), "lamp", E / M_PI);
}

// The unit room lit by a 0.4 m square lamp just under its ceiling, facing
// down, with a 0.4 m block on the floor: shadows and an occluded ceiling.
Scene LitRoomWithABlock() {
  int base = 0;
  std::string obj = BoxObj("room_", {0, 0, 0}, {1, 1, 1}, true, "white", "white", &base);
  obj += BoxObj("block_", {0.15, 0.2, 0}, {0.55, 0.6, 0.4}, false, "grey", "grey", &base);
  obj += "o lamp\nusemtl lamp\nv 0.4 0.3 0.999\nv 0.4 0.7 0.999\nv 0.8 0.7 0.999\nv 0.8 0.3 0.999\n";
  obj += "f " + std::to_string(base + 1) + " " + std::to_string(base + 2) + " " + std::to_string(base + 3) +
         " " + std::to_string(base + 4) + "\n";
  return Parse(obj, "lamp", 1.0);
}

// Area-weighted mean of the leaves' B (red channel) per object.
std::vector<double> ObjectMeans(const Scene& scene, const HierarchicalRadiosity& h) {
  std::vector<double> sum(scene.objects.size(), 0), area(scene.objects.size(), 0);
  for (const HierarchicalNode& n : h.nodes())
    if (n.Leaf()) {
      sum[n.geometry.object] += n.B.x() * n.geometry.area;
      area[n.geometry.object] += n.geometry.area;
    }
  for (size_t o = 0; o < sum.size(); ++o) sum[o] /= area[o];
  return sum;
}

// Whether a corner of either lies in the other's plane.
bool Touch(const Element& a, const Element& b) {
  auto on = [](const Element& of, const Element& plane) {
    for (int c = 0; c < of.corners; ++c)
      if (std::abs((of.v[c] - plane.centroid).dot(plane.normal)) < 1e-9) return true;
    return false;
  };
  return on(a, b) || on(b, a);
}

int RootOf(const HierarchicalRadiosity& h, int node) {
  while (h.nodes()[node].parent >= 0) node = h.nodes()[node].parent;
  return node;
}

std::vector<Eigen::Vector3d> Grey(const Scene& scene, double rho) {
  return std::vector<Eigen::Vector3d>(scene.objects.size(), Eigen::Vector3d::Constant(rho));
}

// The unit cube with only the ceiling emitting, E = 1, rho = 0.5:
// ceiling 1.090909, floor 0.181746, each wall 0.181836: the solution of the
// six patches, which the hierarchy's top level is when nothing may be
// subdivided (min_area above the faces' area).
TEST(Hierarchical, UnitCubeWithAnEmittingCeilingAsSixPatches) {
  const Scene scene = UnitCube(1.0);
  HierarchicalOptions options;
  options.min_area = 2;
  const HierarchicalRadiosity h(scene, Grey(scene, 0.5), options, nullptr);
  const auto b = ObjectMeans(scene, h);  // x0 x1 y0 y1 z0 (floor) z1 (ceiling)
  std::printf(
      "hierarchical unit cube, 6 patches: ceiling %.6f floor %.6f walls %.6f %.6f %.6f %.6f; %d links\n",
      b[5], b[4], b[0], b[1], b[2], b[3], h.stats().links);
  EXPECT_EQ(h.stats().leaves, 6);
  EXPECT_EQ(h.stats().links, 30);
  EXPECT_NEAR(b[5], 1.090909, 1.090909 * 0.01);
  EXPECT_NEAR(b[4], 0.181746, 0.181746 * 0.01);
  for (int wall = 0; wall < 4; ++wall) EXPECT_NEAR(b[wall], 0.181836, 0.181836 * 0.01) << wall;
}

// Refined, the same cube goes to the continuous solution, which the six
// patches only approximate (RadiositySystem converges to ceiling 1.10436,
// floor 0.17131, walls 0.18119 at 3750 elements: the floor 5.7% under the
// six patches' value): within 1% of Gauss-Seidel on 384 elements per face.
TEST(Hierarchical, UnitCubeRefinedMatchesAFineGaussSeidelSolve) {
  const Scene scene = UnitCube(1.0);
  HierarchicalOptions options;
  options.epsilon = 0.2;
  options.min_area = 1.0 / 64;
  const HierarchicalRadiosity h(scene, Grey(scene, 0.5), options, nullptr);
  RadiosityOptions fine;
  fine.mesh.element_size = 1.0 / 8;
  const RadiositySystem system(scene, fine, nullptr);
  const RadiositySolution reference = system.Solve(scene, Grey(scene, 0.5));
  std::vector<double> expected(6, 0), area(6, 0);
  for (int i = 0; i < system.size(); ++i) {
    const Element& e = system.mesh().elements[i];
    expected[e.object] += e.area * reference.B[i].x();
    area[e.object] += e.area;
  }
  const auto b = ObjectMeans(scene, h);
  std::printf(
      "hierarchical unit cube, refined: ceiling %.6f floor %.6f walls %.6f %.6f %.6f %.6f; %d links, %d "
      "leaves, %d iterations; Gauss-Seidel (%d elements) %.6f %.6f %.6f\n",
      b[5], b[4], b[0], b[1], b[2], b[3], h.stats().links, h.stats().leaves, h.stats().iterations,
      system.size(), expected[5] / area[5], expected[4] / area[4], expected[0] / area[0]);
  for (int o = 0; o < 6; ++o) EXPECT_NEAR(b[o], expected[o] / area[o], 0.01 * expected[o] / area[o]) << o;
  EXPECT_GT(h.stats().links, 30);
}

// A closed room emitting E = 1 everywhere with rho = 0.5: B = E / (1 - rho) =
// 2 at every leaf, within 1% (a leaf's B carries the error of its ancestors'
// links, their receiver's mean form factor rather than its own: 0.92% at
// worst, a corner, at min_area 1/64 m^2; 3.7% at 1/256, where the corner
// leaves meet more of the kernel's singularity at the edges). Every link
// carries light here, so the floor for faint links is lowered.
TEST(Hierarchical, FurnaceGivesEOverOneMinusRho) {
  Scene scene = UnitCube(1.0);
  for (Object& o : scene.objects)
    for (Polygon& p : o.polygons) p.material = *scene.FindMaterial("lamp");
  HierarchicalOptions options;
  options.epsilon = 0.3;
  options.min_contribution = 0.01;
  options.min_area = 1.0 / 64;
  const HierarchicalRadiosity h(scene, Grey(scene, 0.5), options, nullptr);
  double worst = 0;
  for (const HierarchicalNode& n : h.nodes())
    if (n.Leaf()) worst = std::max(worst, std::abs(n.B.x() - 2.0) / 2.0);
  const auto b = ObjectMeans(scene, h);
  std::printf(
      "hierarchical furnace: face means %.5f %.5f %.5f %.5f %.5f %.5f, worst leaf error %.4f over %d leaves, "
      "%d links\n",
      b[0], b[1], b[2], b[3], b[4], b[5], worst, h.stats().leaves, h.stats().links);
  for (int o = 0; o < 6; ++o) EXPECT_NEAR(b[o], 2.0, 0.02) << o;
  EXPECT_LT(worst, 0.01);
}

// Energy and reciprocity of the links in a closed room with an occluder,
// every surface emitting (BF refinement refines only the links that carry
// light): every leaf's form factors (its own links and its ancestors') sum
// to 1, and between any two polygons A_P F_PQ = A_Q F_QP.
TEST(Hierarchical, LinksConserveEnergyAndAreReciprocal) {
  Scene scene = LitRoomWithABlock();
  for (Object& o : scene.objects)
    for (Polygon& p : o.polygons) p.material = *scene.FindMaterial("lamp");
  const RayCaster caster(scene);
  HierarchicalOptions options;
  options.epsilon = 0.3;
  options.epsilon = 0.5;
  options.min_contribution = 0.01;
  options.min_area = 1.0 / 64;
  options.visibility_samples = 3;
  const HierarchicalRadiosity h(scene, Grey(scene, 0.5), options, &caster);
  const auto& nodes = h.nodes();
  // Row sums: a leaf's links and its ancestors', area-weighted per polygon.
  const int roots = int(h.roots().size());
  std::vector<double> row(roots, 0), root_area(roots, 0);
  std::vector<std::vector<double>> transfer(roots, std::vector<double>(roots, 0));  // A_P F_PQ
  std::vector<int> root_index(nodes.size(), -1);
  for (int r = 0; r < roots; ++r) root_index[h.roots()[r]] = r;
  for (size_t i = 0; i < nodes.size(); ++i) {
    const int P = root_index[RootOf(h, int(i))];
    for (const HierarchicalLink& link : nodes[i].links)
      transfer[P][root_index[RootOf(h, link.source)]] += nodes[i].geometry.area * link.F;
    if (!nodes[i].Leaf()) continue;
    double sum = 0;
    for (int a = int(i); a >= 0; a = nodes[a].parent)
      for (const HierarchicalLink& link : nodes[a].links) sum += link.F;
    row[P] += nodes[i].geometry.area * sum;
    root_area[P] += nodes[i].geometry.area;
  }
  double worst_row = 0, worst_reciprocity = 0;
  std::string worst_pair;
  for (int P = 0; P < roots; ++P) {
    // The ceiling's part above the lamp sees only the lamp's back, the
    // floor's part under the block nothing: their rows are short by that
    // share (0.16 m^2 of 1). The block's bottom sees nothing.
    const std::string& name = scene.objects[nodes[h.roots()[P]].geometry.object].name;
    if (name == "block_z0") continue;
    const double expected = name == "room_z1" || name == "room_z0" ? 1 - 0.16 : 1;
    worst_row = std::max(worst_row, std::abs(row[P] / root_area[P] - expected));
    // Polygons that touch (the floor and the block's sides) meet the
    // kernel's singularity at their common edge, where min_area stops the
    // refinement (25% apart at 1/64 m^2, 9% at 1/256): left out. The others
    // are limited by the leaves that straddle the other's plane at min_area
    // (half in front, half behind: the walls x0, x1 and the block's side y0,
    // 8.4% apart at 1/64 m^2).
    for (int Q = 0; Q < roots; ++Q)
      if ((transfer[P][Q] > 0.01 * root_area[P] || transfer[Q][P] > 0.01 * root_area[Q]) &&
          !Touch(nodes[h.roots()[P]].geometry, nodes[h.roots()[Q]].geometry))
        if (std::abs(transfer[P][Q] - transfer[Q][P]) / transfer[P][Q] > worst_reciprocity) {
          worst_reciprocity = std::abs(transfer[P][Q] - transfer[Q][P]) / transfer[P][Q];
          worst_pair = name + " <- " + scene.objects[nodes[h.roots()[Q]].geometry.object].name;
        }
  }
  std::printf(
      "hierarchical closed room: worst row-sum error %.4f, worst polygon reciprocity error %.4f (%s), %d "
      "links\n",
      worst_row, worst_reciprocity, worst_pair.c_str(), h.stats().links);
  EXPECT_LT(worst_row, 0.03);
  EXPECT_LT(worst_reciprocity, 0.15);
}

// A smaller epsilon refines more links and comes nearer the converged
// Gauss-Seidel solution of a fine mesh (RadiositySystem::Solve).
TEST(Hierarchical, SmallerEpsilonGivesMoreLinksAndASmallerError) {
  const Scene scene = LitRoomWithABlock();
  const RayCaster caster(scene);
  std::vector<Eigen::Vector3d> rho(scene.objects.size(), Eigen::Vector3d(0.7, 0.6, 0.5));
  rho[*scene.FindObject("block_z1")] = {0.3, 0.3, 0.3};
  RadiosityOptions fine;
  fine.mesh.element_size = 1.0 / 8;
  const RadiositySystem system(scene, fine, &caster);
  const RadiositySolution reference = system.Solve(scene, rho);
  double previous_error = 1e9;
  int previous_links = 0;
  for (const double epsilon : {2.0, 1.0, 0.5}) {
    HierarchicalOptions options;
    options.epsilon = epsilon;
    options.min_area = 1.0 / 64;
    const HierarchicalRadiosity h(scene, rho, options, &caster);
    const auto B = h.SampleMesh(system.mesh(), HierarchicalRadiosity::Quantity::kRadiosity);
    double d = 0, r = 0;
    for (int i = 0; i < system.size(); ++i) {
      const double a = system.mesh().elements[i].area;
      d += a * (B[i] - reference.B[i]).squaredNorm();
      r += a * reference.B[i].squaredNorm();
    }
    const double error = std::sqrt(d / r);
    std::printf(
        "hierarchical epsilon %.3f: %d links, %d leaves, %d iterations, relative RMS error %.4f vs "
        "Gauss-Seidel on %d elements\n",
        epsilon, h.stats().links, h.stats().leaves, h.stats().iterations, error, system.size());
    EXPECT_GT(h.stats().links, previous_links) << epsilon;
    EXPECT_LT(error, previous_error) << epsilon;
    previous_error = error;
    previous_links = h.stats().links;
  }
  EXPECT_LT(previous_error, 0.05);
}

// The final gather over the links (each element's own form factor to the
// linked sources) comes nearer the Gauss-Seidel indirect irradiance
// (synthetic.h IndirectIrradiance) than the leaves' piecewise-constant one.
TEST(Hierarchical, FinalGatherBeatsTheLeavesOnIndirectLight) {
  const Scene scene = LitRoomWithABlock();
  const RayCaster caster(scene);
  const std::vector<Eigen::Vector3d> rho = Grey(scene, 0.6);
  RadiosityOptions fine;
  fine.mesh.element_size = 1.0 / 8;
  const RadiositySystem system(scene, fine, &caster);
  const auto reference =
      IndirectIrradiance(system, system.Solve(scene, rho), system.Emission(scene, nullptr));
  HierarchicalOptions options;
  options.epsilon = 0.5;
  options.min_area = 1.0 / 64;
  const HierarchicalRadiosity h(scene, rho, options, &caster);
  auto error = [&](const std::vector<Eigen::Vector3d>& H) {
    double d = 0, r = 0;
    for (int i = 0; i < system.size(); ++i) {
      const double a = system.mesh().elements[i].area;
      d += a * (H[i] - reference[i]).cwiseAbs().sum();
      r += a * reference[i].cwiseAbs().sum();
    }
    return d / r;
  };
  const double leaves =
      error(h.SampleMesh(system.mesh(), HierarchicalRadiosity::Quantity::kIndirectIrradiance));
  const double gathered = error(h.GatherIndirect(system.mesh(), &caster));
  std::printf(
      "hierarchical indirect irradiance vs Gauss-Seidel (relative L1): leaves %.4f, final gather %.4f\n",
      leaves, gathered);
  EXPECT_LT(gathered, leaves);
  EXPECT_LT(gathered, 0.05);
}

TEST(Hierarchical, OptionsAreChecked) {
  HierarchicalOptions options;
  options.epsilon = 0;
  try {
    options.Check();
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("epsilon must be positive"), std::string::npos) << e.what();
  }
  options = {};
  options.visibility_samples = 0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  options = {};
  options.min_area = -1;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  const Scene scene = UnitCube(1.0);
  EXPECT_THROW(HierarchicalRadiosity(scene, {Eigen::Vector3d::Zero()}, {}, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace lumiere
