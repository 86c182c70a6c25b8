#include "core/geometry/surfaces.h"

#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "core/geometry/test_shapes.h"
#include "core/io/obj_reader.h"

namespace lumiere {
namespace {

Scene Parse(const std::string& text) {
  Warnings warnings;
  return ParseObj(text, "scene.obj", &warnings).scene;
}

// A box from `lo` to `hi` as `o NAME` with six outward quads (vertex
// indices from `first`), one line each; `reversed` lists faces (0-5) written
// the other way round.
std::string Box(const std::string& name, Eigen::Vector3d lo, Eigen::Vector3d hi, int first,
                std::vector<int> reversed = {}, bool bottom = true) {
  std::ostringstream out;
  out << "o " << name << "\n";
  for (int i = 0; i < 8; ++i)
    out << "v " << (i & 1 ? hi.x() : lo.x()) << " " << (i & 2 ? hi.y() : lo.y()) << " "
        << (i & 4 ? hi.z() : lo.z()) << "\n";
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int f = 0; f < 6; ++f) {
    if (!bottom && f == 0) continue;
    std::vector<int> v(faces[f], faces[f] + 4);
    if (std::find(reversed.begin(), reversed.end(), f) != reversed.end()) std::reverse(v.begin(), v.end());
    out << "f";
    for (int i : v) out << " " << first + i;
    out << "\n";
  }
  return out.str();
}

double Volume6(const Scene& scene, const Object& o) {
  double v = 0;
  for (const Triangle& t : o.triangles)
    v += scene.positions[t.v[0]].dot(scene.positions[t.v[1]].cross(scene.positions[t.v[2]]));
  return v;
}

TEST(RepairOrientation, TurnsFacesAgainstTheirNeighboursAndClosedBoxesOutward) {
  // A room (the shell: its faces turned inward below) holding a box with
  // two faces reversed and a box wound inward all over.
  std::string text = Box("room", {0, 0, 0}, {4, 3, 5}, 1, {0, 1, 2, 3, 4, 5});
  text += Box("box", {1, 0, 1}, {2, 1, 2}, 9, {1, 3});
  text += Box("inside_out", {2.5, 0, 2.5}, {3, 0.5, 3}, 17, {0, 1, 2, 3, 4, 5});
  Scene scene = Parse(text);
  const auto repairs = RepairOrientation(&scene);
  ASSERT_EQ(repairs.size(), 2u);
  EXPECT_EQ(repairs[0].object, 1);
  EXPECT_EQ(repairs[0].lines, (std::vector<int>{26, 28}));  // faces 1 and 3 of the box
  EXPECT_EQ(repairs[0].rule, "outward: the surface is closed");
  EXPECT_EQ(repairs[1].object, 2);
  EXPECT_EQ(repairs[1].lines.size(), 6u);
  EXPECT_LT(Volume6(scene, scene.objects[0]), 0);  // the room faces in, as written
  EXPECT_GT(Volume6(scene, scene.objects[1]), 0);
  EXPECT_GT(Volume6(scene, scene.objects[2]), 0);
  EXPECT_EQ(scene.objects[1].turned_lines, (std::vector<int>{26, 28}));
  // Fronts follow the loops.
  for (const Object& o : scene.objects)
    for (const Polygon& p : o.polygons) {
      std::vector<Eigen::Vector3d> loop;
      for (int i : p.position) loop.push_back(scene.positions[i]);
      EXPECT_GT(NewellNormal(loop).dot(p.front), 0);
    }
}

TEST(RepairOrientation, AClosedShellHoldingTheSceneFacesIn) {
  Scene scene = Parse(Box("room", {0, 0, 0}, {4, 3, 5}, 1) + Box("box", {1, 0, 1}, {2, 1, 2}, 9));
  const auto repairs = RepairOrientation(&scene);
  ASSERT_EQ(repairs.size(), 1u);
  EXPECT_EQ(repairs[0].object, 0);
  EXPECT_EQ(repairs[0].lines.size(), 6u);
  EXPECT_EQ(repairs[0].rule, "into the room: the surface is closed and holds the scene");
  EXPECT_LT(Volume6(scene, scene.objects[0]), 0);
}

TEST(RepairOrientation, OpenSurfacesFollowTheLargerPartAndConsistentOnesStay) {
  // A box without its bottom (the Cornell box's blocks), one side reversed.
  Scene scene = Parse(Box("block", {1, 0, 1}, {2, 1, 2}, 1, {2}, false) +
                      Box("backwards", {3, 0, 3}, {4, 1, 4}, 9, {1, 2, 3, 4, 5}, false));
  const auto repairs = RepairOrientation(&scene);
  ASSERT_EQ(repairs.size(), 1u);  // "backwards" is consistent: one-sided as written
  EXPECT_EQ(repairs[0].object, 0);
  EXPECT_EQ(repairs[0].lines, (std::vector<int>{11}));
  EXPECT_EQ(repairs[0].rule, "to agree with their neighbours");
}

TEST(RepairOrientation, DuplicatedVerticesStillConnectFaces) {
  // Two triangles of one quad, each with its own vertices, one reversed.
  Scene scene = Parse("o q\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 4 6 5\n");
  const auto repairs = RepairOrientation(&scene);
  ASSERT_EQ(repairs.size(), 1u);
  EXPECT_EQ(repairs[0].lines.size(), 1u);
  EXPECT_NEAR(scene.objects[0].polygons[0].front.dot(scene.objects[0].polygons[1].front), 1, 1e-12);
}

// A 2 m x 1 m wall cut into cells x cells squares, each two triangles,
// sharing vertices; `jitter` moves every inner vertex off the plane.
std::string TriangulatedWall(int cells, double jitter = 0, bool own_vertices = false,
                             bool edges_too = false) {
  std::ostringstream out;
  out.precision(10);
  out << "o wall\n";
  std::mt19937 random(7);
  std::uniform_real_distribution<double> offset(-jitter, jitter);
  auto vertex = [&](int i, int j) {
    const bool inner = edges_too || (i > 0 && j > 0 && i < cells && j < cells);
    out << "v " << 2.0 * i / cells << " " << 1.0 * j / cells << " " << (inner ? offset(random) : 0.0) << "\n";
  };
  if (!own_vertices)
    for (int j = 0; j <= cells; ++j)
      for (int i = 0; i <= cells; ++i) vertex(i, j);
  int next = 1;
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      auto id = [&](int di, int dj) { return (j + dj) * (cells + 1) + (i + di) + 1; };
      if (own_vertices) {
        vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1);
        out << "f " << next << " " << next + 1 << " " << next + 2 << "\nf " << next << " " << next + 2 << " "
            << next + 3 << "\n";
        next += 4;
      } else {
        out << "f " << id(0, 0) << " " << id(1, 0) << " " << id(1, 1) << "\nf " << id(0, 0) << " " << id(1, 1)
            << " " << id(0, 1) << "\n";
      }
    }
  return out.str();
}

TEST(MergeCoplanar, ATriangulatedWallBecomesOneQuad) {
  for (bool own_vertices : {false, true}) {
    Scene scene = Parse(TriangulatedWall(8, 0, own_vertices));
    ASSERT_EQ(scene.objects[0].triangles.size(), 128u);
    const CoplanarMerge stats = MergeCoplanar(&scene);
    EXPECT_EQ(stats.polygons_before, 128u);
    ASSERT_EQ(scene.objects[0].polygons.size(), 1u) << own_vertices;
    const Polygon& wall = scene.objects[0].polygons[0];
    EXPECT_EQ(wall.position.size(), 4u);  // the cuts' vertices along the edges dropped
    EXPECT_NEAR(wall.area, 2.0, 1e-12);
    EXPECT_EQ(scene.objects[0].triangles.size(), 2u);
    EXPECT_EQ(wall.line, 2 + (own_vertices ? 4 : 81));  // the first face's
  }
}

TEST(MergeCoplanar, FlattensAWallWithinAMillimetreOfItsPlane) {
  // A scan: inner vertices up to 0.5 mm off the plane; the outline is exact.
  Scene inner = Parse(TriangulatedWall(8, 0.0005));
  CoplanarMerge stats = MergeCoplanar(&inner);
  ASSERT_EQ(inner.objects[0].polygons.size(), 1u);
  EXPECT_EQ(inner.objects[0].polygons[0].position.size(), 4u);
  EXPECT_EQ(stats.flattened_polygons, 1u);
  EXPECT_EQ(stats.largest_move, 0.0);
  EXPECT_NEAR(inner.objects[0].polygons[0].front.z(), 1.0, 1e-6);
  EXPECT_NEAR(inner.objects[0].polygons[0].area, 2.0, 1e-9);
  // Every vertex jittered: the outline's corners move onto the fitted plane.
  Scene all = Parse(TriangulatedWall(8, 0.0005, false, true));
  stats = MergeCoplanar(&all);
  ASSERT_EQ(all.objects[0].polygons.size(), 1u);
  const Polygon& wall = all.objects[0].polygons[0];
  EXPECT_GT(stats.largest_move, 0.0);
  EXPECT_LE(stats.largest_move, kNearPlanarDistance);
  const double offset = wall.front.dot(all.positions[wall.position[0]]);
  for (int i : wall.position) EXPECT_NEAR(wall.front.dot(all.positions[i]), offset, 1e-12);
  for (const Triangle& t : all.objects[0].triangles)
    for (int i : t.v) EXPECT_NEAR(wall.front.dot(all.positions[i]), offset, 1e-12);
}

TEST(MergeCoplanar, FlattensASmoothShadedCurveAndKeepsItsShadingFaces) {
  for (bool smooth : {false, true}) {
    Scene strip = Parse(CurvedStripObj(smooth));
    const CoplanarMerge stats = MergeCoplanar(&strip);
    ASSERT_EQ(strip.objects[0].polygons.size(), 1u);
    EXPECT_EQ(stats.flattened_polygons, 1u);
    for (int n : strip.objects[0].polygons[0].normal) EXPECT_EQ(n, -1);  // the merged polygon is flat
    // The faces as read, for shading: four triangles with their corners' normals.
    ASSERT_EQ(strip.shading_faces.size(), smooth ? 4u : 0u);
    for (const ShadingFace& f : strip.shading_faces)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(strip.normals[f.normal[c]].x(), strip.positions[f.position[c]].x() / 3, 1e-5);
  }
}

TEST(MergeCoplanar, AJitteredWallWithAHoleStaysAsItWas) {
  // 80 x 80 cells of a scan (inner vertices 0.5 mm off), the middle 20 x 20
  // cut out: the near-planar region's outline is two loops, so no merge; each
  // face is tried near-planar once (the merge stays about linear in faces).
  const int n = 80;
  std::string obj = "o wall\n";
  std::mt19937 random(5);
  std::uniform_real_distribution<double> offset(-0.0005, 0.0005);
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const bool inner = i > 0 && j > 0 && i < n && j < n;
      obj += "v " + std::to_string(4.0 * i / n) + " " + std::to_string(2.5 * j / n) + " " +
             std::to_string(inner ? offset(random) : 0.0) + "\n";
    }
  size_t faces = 0;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      if (i >= 30 && i < 50 && j >= 30 && j < 50) continue;
      const int a = j * (n + 1) + i + 1, b = a + 1, c = a + n + 2, d = a + n + 1;
      obj += "f " + std::to_string(a) + " " + std::to_string(b) + " " + std::to_string(c) + "\nf " +
             std::to_string(a) + " " + std::to_string(c) + " " + std::to_string(d) + "\n";
      faces += 2;
    }
  Scene holed = Parse(obj);
  const CoplanarMerge stats = MergeCoplanar(&holed);
  EXPECT_EQ(stats.flattened_polygons, 0u);
  EXPECT_GT(holed.objects[0].polygons.size(), faces / 2);
}

TEST(MergeCoplanar, LeavesRoughSurfacesHolesMaterialsAndTextureSeamsAlone) {
  Scene rough = Parse(TriangulatedWall(8, 0.003));  // 3 mm off the plane: not flat
  const CoplanarMerge stats = MergeCoplanar(&rough);
  // Two triangles whose four corners happen to lie within 1 mm of a plane
  // merge; no larger region does.
  EXPECT_GT(rough.objects[0].polygons.size(), 64u);
  for (const Polygon& p : rough.objects[0].polygons) EXPECT_LE(p.position.size(), 4u);
  EXPECT_LT(stats.flattened_polygons, 32u);
  // A square ring of eight quads: its outline is two loops.
  std::string ring = "o ring\n";
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) ring += "v " + std::to_string(i) + " " + std::to_string(j) + " 0\n";
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      if (i == 1 && j == 1) continue;
      const int a = j * 4 + i + 1;
      ring += "f " + std::to_string(a) + " " + std::to_string(a + 1) + " " + std::to_string(a + 5) + " " +
              std::to_string(a + 4) + "\n";
    }
  Scene holed = Parse(ring);
  MergeCoplanar(&holed);
  EXPECT_EQ(holed.objects[0].polygons.size(), 8u);
  Scene two = Parse("o q\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nusemtl a\nf 1 2 3\nusemtl b\nf 1 3 4\n");
  MergeCoplanar(&two);
  EXPECT_EQ(two.objects[0].polygons.size(), 2u);
  Scene seam = Parse(
      "o q\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvt 0.5 0.5\n"
      "f 1/1 2/2 3/3\nf 1/1 3/5 4/4\n");
  MergeCoplanar(&seam);
  EXPECT_EQ(seam.objects[0].polygons.size(), 2u);
  Scene textured = Parse(
      "o q\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 "
      "4/4\n");
  MergeCoplanar(&textured);
  ASSERT_EQ(textured.objects[0].polygons.size(), 1u);
  EXPECT_TRUE(textured.objects[0].polygons[0].HasTexcoords());
}

}  // namespace
}  // namespace lumiere
