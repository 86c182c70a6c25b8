// Polygons for the form-factor closed forms, shared by the tests
// (core/render/form_factor_test.cpp, core/render/hemicube_test.cpp) and `lumiere bench`.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

namespace lumiere {

using Loop = std::vector<Eigen::Vector3d>;

// An axis-aligned w x d rectangle in the plane z = h, counter-clockwise seen
// from above (its front faces +z), or from below when `facing_down`.
inline Loop Rectangle(double w, double d, double h, bool facing_down) {
  Loop r = {{0, 0, h}, {w, 0, h}, {w, d, h}, {0, d, h}};
  if (facing_down) std::reverse(r.begin(), r.end());
  return r;
}

// A regular polygon of `sides` corners on the circle of `radius` about the
// z axis in the plane z = h, oriented as Rectangle.
inline Loop Disc(double radius, double h, int sides, bool facing_down) {
  Loop d;
  for (int i = 0; i < sides; ++i)
    d.emplace_back(radius * std::cos(2 * M_PI * i / sides), radius * std::sin(2 * M_PI * i / sides), h);
  if (facing_down) std::reverse(d.begin(), d.end());
  return d;
}

}  // namespace lumiere
