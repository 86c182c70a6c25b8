#include "core/render/clusters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iterator>
#include <sstream>

#include "core/geometry/raycaster.h"
#include "core/geometry/test_shapes.h"
#include "core/io/obj_reader.h"
#include "core/render/radiosity.h"

namespace lumiere {
namespace {

Scene Sphere(double r, int rings, bool inward = false) {
  std::string obj = SphereObj(r, rings, false);
  if (inward) {  // each face's corners in reverse
    std::istringstream in(obj);
    std::string line, turned;
    while (std::getline(in, line)) {
      if (line.rfind("f ", 0) == 0) {
        std::istringstream corners(line.substr(2));
        std::vector<std::string> c{std::istream_iterator<std::string>(corners), {}};
        line = "f";
        for (auto it = c.rbegin(); it != c.rend(); ++it) line += " " + *it;
      }
      turned += line + "\n";
    }
    obj = turned;
  }
  Warnings warnings;
  return ParseObj(obj, "ball.obj", &warnings).scene;
}

Eigen::Vector3d FaceFront(const ClusterFace& f) {
  return (f.v[1] - f.v[0]).cross(f.v[2] - f.v[0]).cast<double>().normalized();
}

TEST(Clusters, EveryFaceOnceWithinTheTurnAndTheSize) {
  const Scene scene = Sphere(0.5, 24);
  MeshOptions options;
  options.element_size = 0.3;
  const Mesh mesh = BuildMesh(scene, options);
  const size_t triangles = scene.objects[0].triangles.size();
  ASSERT_GT(triangles, 2000u);
  size_t faces = 0, clusters = 0;
  double face_area = 0, element_area = 0;
  for (const Element& e : mesh.elements) {
    if (!e.Cluster()) {  // a piece no cluster took, of a polygon one did
      ASSERT_EQ(e.corners, 3);
      ++faces;
      element_area += e.area;
      continue;
    }
    ++clusters;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    for (const ClusterFace& f : e.faces) {
      // No face turned more than twice the cone from the proxy's normal
      // (their mean when it took them; a little more at the end).
      EXPECT_GT(FaceFront(f).dot(e.normal), std::cos(2 * kClusterCone + 0.1));
      for (const auto& v : f.v) lo = lo.cwiseMin(v.cast<double>()), hi = hi.cwiseMax(v.cast<double>());
      face_area += f.area;
    }
    EXPECT_LE((hi - lo).norm(), std::sqrt(2.0) * options.element_size + 1e-6);
    // The proxy: its area the faces' projected onto its plane, at most theirs.
    double own = 0;
    Eigen::Vector3d projected = Eigen::Vector3d::Zero();
    for (const ClusterFace& f : e.faces) {
      own += f.area;
      projected += f.area * FaceFront(f);
    }
    EXPECT_NEAR(e.area, projected.norm(), 1e-6 * own);
    EXPECT_LE(e.area, own * (1 + 1e-9));
    EXPECT_GE(e.area, std::cos(kClusterCone) * own * (1 - 1e-6));  // the mean cosine kept
    // Its centroid on the surface (a face's centroid: on the sphere's chord, 1 cm in at most).
    EXPECT_NEAR(e.centroid.norm(), 0.5, 0.01);
    faces += e.faces.size();
    element_area += own;
  }
  EXPECT_EQ(faces, triangles);
  EXPECT_NEAR(element_area, scene.objects[0].Area(), 1e-4 * element_area);
  // Far fewer elements than faces: a box of diagonal 0.3 m holds at most
  // 0.045 m^2 of the sphere's 3.1 m^2 (70 clusters); grown greedily, about
  // twice as many.
  EXPECT_LT(mesh.elements.size(), 160u);
  printf("%zu elements (%zu clusters) for %zu triangles\n", mesh.elements.size(), clusters, triangles);
  EXPECT_GT(clusters, 0.9 * mesh.elements.size());
}

TEST(Clusters, TheCountFollowsTheElementSizeNotTheTessellation) {
  MeshOptions options;
  options.element_size = 0.3;
  const size_t coarse = BuildMesh(Sphere(0.5, 24), options).elements.size();
  const size_t fine = BuildMesh(Sphere(0.5, 96), options).elements.size();  // 16 times the triangles
  EXPECT_LT(double(fine), 1.5 * double(coarse));
  options.cluster = false;
  EXPECT_GT(BuildMesh(Sphere(0.5, 96), options).elements.size(), 18000u);  // each triangle its own
}

// A polygon of n corners on a circle of radius r in z = 0 (a fan of slivers
// once triangulated), facing +z.
Scene Disc(int n, double r) {
  std::string obj = "o disc\n";
  for (int k = 0; k < n; ++k)
    obj += "v " + std::to_string(r * std::cos(2 * M_PI * k / n)) + " " +
           std::to_string(r * std::sin(2 * M_PI * k / n)) + " 0\n";
  obj += "f";
  for (int k = 1; k <= n; ++k) obj += " " + std::to_string(k);
  Warnings warnings;
  return ParseObj(obj + "\n", "disc.obj", &warnings).scene;
}

// Slivers (a fan's) are halved along their length, not cut n x n, and the
// clusters grow compact: the count follows the area, as a grid's would.
TEST(Clusters, AFanOfSliversGivesAboutTheAreaOverTheElementSize) {
  const Scene scene = Disc(2000, 1.9);
  MeshOptions options;
  options.element_size = 0.25;
  const Mesh mesh = BuildMesh(scene, options);
  const double area = M_PI * 1.9 * 1.9, full = options.element_size * options.element_size;
  printf("%zu elements for %.1f m^2 (%.0f of a full element each)\n", mesh.elements.size(), area,
         area / full);
  EXPECT_LT(double(mesh.elements.size()), 4 * area / full);
  double sum = 0;
  for (const Element& e : mesh.elements) sum += e.Cluster() ? e.area : e.area;
  EXPECT_NEAR(sum, area, 0.01 * area);  // flat: the proxies' areas are the pieces'
}

TEST(Clusters, PointsLieOnTheFacesSpreadByArea) {
  const Scene scene = Sphere(0.5, 48);
  MeshOptions options;
  options.element_size = 0.3;
  const Mesh mesh = BuildMesh(scene, options);
  const Element& e = mesh.elements[mesh.elements.size() / 2];
  ASSERT_TRUE(e.Cluster());
  for (int k : {1, 2, 4}) {
    const auto points = e.Points(k);
    ASSERT_EQ(points.size(), size_t(k * k));
    for (const auto& p : points) {
      // On the faces: between the sphere and its chords (a face spans under 4 degrees).
      EXPECT_LE(p.norm(), 0.5 + 1e-6);
      EXPECT_GT(p.norm(), 0.5 * std::cos(4 * M_PI / 180));
    }
  }
  // Sixteen points spread over the cluster: their mean near the faces' area centroid.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), centroid = Eigen::Vector3d::Zero();
  double area = 0;
  for (const auto& p : e.Points(4)) mean += p / 16.0;
  for (const ClusterFace& f : e.faces) {
    centroid += f.area * ((f.v[0] + f.v[1] + f.v[2]) / 3.0f).cast<double>();
    area += f.area;
  }
  EXPECT_LT((mean - centroid / area).norm(), 0.05);
}

// Inside a closed sphere of clusters every row of form factors sums to 1
// (all it sees is itself), and A_i F_ij = A_j F_ji.
TEST(Clusters, RowSumsAreOneInsideAClosedSphere) {
  Scene scene = Sphere(1.0, 32, true);
  // The room's shell faces in (the reader's orientation rule).
  ASSERT_LT(scene.objects[0].polygons[0].front.dot(scene.positions[scene.objects[0].polygons[0].position[0]]),
            0);
  RadiosityOptions options;
  options.mesh.element_size = 0.35;
  const RayCaster caster(scene);
  const RadiositySystem system(scene, options, &caster);
  const int n = system.size();
  ASSERT_GT(n, 20);
  ASSERT_LT(n, 400);
  const Mesh& mesh = system.mesh();
  double worst = 0, mismatch = 0, total = 0;
  for (int i = 0; i < n; ++i) {
    double sum = 0;
    for (int j = 0; j < n; ++j) {
      sum += system.F(i, j);
      const double a = mesh.elements[i].area * system.F(i, j), b = mesh.elements[j].area * system.F(j, i);
      mismatch += std::abs(a - b);
      total += a + b;
    }
    worst = std::max(worst, std::abs(sum - 1));
  }
  printf("largest row sum error %.4f, reciprocity mismatch %.4f of the exchange\n", worst, mismatch / total);
  // A cluster's own share (F_ii: 0 here, as for a planar element) and the
  // proxy's approximation (measured: 2.8% and 1.2%).
  EXPECT_LT(worst, 0.05);
  EXPECT_LT(mismatch / total, 0.03);
}

}  // namespace
}  // namespace lumiere
