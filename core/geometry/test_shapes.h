// OBJ text of small shapes shared by the tests of the merge
// (core/geometry/surfaces_test.cpp), of shading (core/render/synthetic_test.cpp),
// of clusters (core/render/clusters_test.cpp), of radiosity and of the
// specular rungs.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>

namespace lumiere {

// The unit cube's corners (OBJ vertices 1-4 at z = 0, 5-8 at z = 1).
inline const std::string kUnitCubeVertices = R"(
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
)";

// Two faces of a cylinder of radius 3 m about the y axis, 5.4 cm wide each
// (the second's far corners within 0.97 mm of the first's plane), with their
// corners' exact normals (1.03 degrees apart) where `smooth`.
inline std::string CurvedStripObj(bool smooth) {
  std::string obj = "o strip\n";
  for (int k = 0; k <= 2; ++k) {
    const double a = 0.018 * (k - 1), x = 3 * std::sin(a), z = 3 * std::cos(a) - 3;
    obj += "v " + std::to_string(x) + " 0 " + std::to_string(z) + "\nv " + std::to_string(x) + " 1 " +
           std::to_string(z) + "\nvn " + std::to_string(std::sin(a)) + " 0 " + std::to_string(std::cos(a)) +
           "\n";
  }
  return obj + (smooth ? "f 1//1 3//2 4//2 2//1\nf 3//2 5//3 6//3 4//2\n" : "f 1 3 4 2\nf 3 5 6 4\n");
}

// A UV sphere of radius r about the origin, `rings` x 2 `rings` faces wound
// outward, with its exact normals as `vn` where `smooth`.
inline std::string SphereObj(double r, int rings, bool smooth) {
  std::string obj = "o ball\n";
  const int segments = 2 * rings;
  auto id = [&](int i, int j) { return i * segments + (j % segments) + 1; };
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double theta = M_PI * i / rings, phi = 2 * M_PI * j / segments;
      const Eigen::Vector3d n(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                              std::cos(theta));
      obj += "v " + std::to_string(r * n.x()) + " " + std::to_string(r * n.y()) + " " +
             std::to_string(r * n.z()) + "\n";
      if (smooth)
        obj +=
            "vn " + std::to_string(n.x()) + " " + std::to_string(n.y()) + " " + std::to_string(n.z()) + "\n";
    }
  auto corner = [&](int v) { return " " + std::to_string(v) + (smooth ? "//" + std::to_string(v) : ""); };
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (i > 0) obj += "f" + corner(a) + corner(b) + corner(d) + "\n";
      if (i + 1 < rings) obj += "f" + corner(d) + corner(b) + corner(c) + "\n";
    }
  return obj;
}

}  // namespace lumiere
