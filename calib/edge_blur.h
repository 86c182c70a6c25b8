// The photo's blur, measured where the scene is known best: across the outer
// edges of the tags' black squares, whose place the registration gives.
//
// Each edge's pixels (their centres within 3 px and 0.8 cells of the
// projected edge, between 20% and 80% of its length) are fitted with the
// edge-spread function of a Gaussian blur seen through pixels of unit area
// (the sensor's own box filter, or Cycles' box pixel filter): v = a + b S(d),
// S(d) = integral over the pixel [d - 1/2, d + 1/2] of Phi(t / sigma) dt, d the
// pixel centre's signed distance from the edge (white side positive), a and
// b per edge, sigma shared (a sharp edge: sigma 0, S a unit ramp).
#pragma once

#include <optional>

#include "calib/grey_image.h"
#include "calib/registration.h"
#include "core/io/bundle.h"

namespace lumiere {

struct EdgeBlur {
  double sigma_px = 0;   // Gaussian blur beyond the pixels' area, pixels
  double spread_px = 0;  // the edge's whole spread, sqrt(sigma^2 + 1/12), pixels
  size_t edges = 0;      // edges fitted
  size_t samples = 0;    // pixels fitted
};

// `linear`: the detection frame in linear light (ReadDetectionPictures' `linear`).
// Only the used tags count; nullopt when no edge has enough pixels (8 on each
// side).
std::optional<EdgeBlur> MeasureEdgeBlur(const GreyImage& linear, const TagSet& tags,
                                        const Registration& registration);

}  // namespace lumiere
