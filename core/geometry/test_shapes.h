// OBJ text of small shapes shared by the tests of the merge
// (core/geometry/surfaces_test.cpp) and of shading (core/render/synthetic_test.cpp).
#pragma once

#include <cmath>
#include <string>

namespace lumiere {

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

}  // namespace lumiere
