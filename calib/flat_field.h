// Flat field (vignetting) and black level from photos of a uniform surface
// and of a dark frame (lens capped). The falloff is fitted per channel as a
// smooth radial polynomial around the image centre, so pixel noise and dust
// do not enter the correction: F(r) = k0 + k1 r^2 + k2 r^4 + k3 r^6, r the
// distance from the centre over the half-diagonal, normalised to 1 at the
// centre (docs/radiometry.md).
#pragma once

#include <array>
#include <vector>

#include "core/io/image.h"

namespace lumiere {

struct FlatFieldFit {
  Image flat;                              // relative sensitivity per pixel, 1 at the centre
  double black_level = 0;                  // linear, from the dark frames (0 without them)
  std::array<double, 3> corner_falloff{};  // flat at the corners (r = 1), per channel
  double fit_rms = 0;                      // relative RMS of the fit on the uniform photos
  size_t saturated = 0;                    // pixels left out of the fit
};

// `uniform`: linear images of a uniform surface (averaged); `dark`: linear
// dark frames (may be empty); `saturated`: per uniform image, its saturated
// pixels (left out). All images must have one size (checked by the caller).
FlatFieldFit FitFlatField(const std::vector<Image>& uniform,
                          const std::vector<std::vector<uint8_t>>& saturated, const std::vector<Image>& dark);

}  // namespace lumiere
