// How much each observed object's rd depends on the reflectance assumed for
// the objects recovery could not see (the method: "objects not seen still take
// part in the illumination with a documented default"). That default, the
// observed objects' area-weighted mean rd, is a guess: a surface lit much by
// unseen ones inherits the guess's error. Used wherever the tags' paper does
// not fit the unobserved rd (pipeline/recover.cpp, docs/stability.md): no
// paper is seen, it sets the photometric scale (the exposure unknown), or its
// fit stopped at a bound of rd (then the guess is that bound).
//
// First order, from the recovered solution: an observed object's radiosity
// is pinned by its pixels (B = pi L), so a change d of the unobserved
// objects' rd moves their radiosity by dB_u = d H_u + rho_u F_uu dB_u (their
// irradiance, and their light on each other) and each observed element's
// irradiance by dH_i = sum_u F_iu dB_u. With r_c the object's area-weighted
// dH / H per channel, its rd (photo / irradiance) moves by about r_c rd_c.
// Where the paper sets the scale s, s follows the paper's irradiance, and
// the observed radiosity (pi photo x s) follows s: with beta the share of an
// irradiance the observed surfaces give, d ln s = r_p / (1 - beta_p) over
// the paper's pixels, and rd moves by rd_c ((1 - beta_c) d ln s - r_c).
// The unobserved objects all take the same mean, so their errors are taken
// to go together (taken as independent, added in quadrature, the prediction
// fell to half the measured error at 1/16 scale: docs/stability.md).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/inverse/inverse.h"
#include "core/render/forward.h"

namespace lumiere {

struct UnobservedSensitivity {
  bool measured = false;
  bool paper_scale = false;   // the paper set the scale (its own light moved with the guess)
  bool fit_at_bound = false;  // the paper fitted the unobserved rd, but only to a bound (0 or 0.95)
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();
  std::vector<double> rd_error;  // per object (0 where not observed): RMS over channels of rd_c r_c
  // Per object: the unobserved object whose guess moves its light most (the
  // one to photograph), -1 none.
  std::vector<int> largest_source;
};

// d = the spread of the guess: the area-weighted standard deviation of the
// observed objects' rd per channel (with Bessel's correction for their
// effective number; sqrt(1/12), rd uniform on [0, 1], for a single one), how
// far another surface of this room may be from their mean. `guessed`: the unobserved objects whose rd is the
// mean. `scale_reference`: the tags' paper where it set the photometric scale
// (the exposure unknown), whose irradiance the guess moves too, or null.
UnobservedSensitivity MeasureUnobservedSensitivity(const ForwardModel& forward,
                                                   const DiffuseRecovery& recovery,
                                                   const std::vector<size_t>& guessed,
                                                   const PhotometricReference* scale_reference = nullptr);

}  // namespace lumiere
