// The ladder's Ward rungs for one object (core/inverse/ladder.h):
// isotropic and anisotropic lobes fitted to its pixels, scored as the other
// rungs (core/inverse/rung_fit.h), each with its own threshold and the
// standard errors of its parameters.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/inverse/ladder.h"
#include "core/inverse/rung_fit.h"
#include "core/inverse/specular.h"

namespace lumiere {

// The Ward fits' bounds: rd, rs in [0, 1] per channel, each alpha in
// [kWardAlphaMin, kWardAlphaMax] (RMS slopes).
inline constexpr double kWardAlphaMin = 0.005;
inline constexpr double kWardAlphaMax = 1.0;

// Isotropic Ward: alpha by variable projection on a log grid (rd, rs linear
// for each alpha), then rd, rs, alpha refined together by Ceres (Huber loss
// at 3 sigma of the noise), on about 1000 pixels spread over the object.
// `seed`, an earlier climb's isotropic rung of this object (or null): its
// alpha joins the grid. The rest of the room through the lobe is `room`'s
// (at each grid alpha; held at the grid's best while Ceres refines, then
// taken again at the fit's alpha: `with_room`, where given, gets d with
// that as its G), or d.G where `room` is null.
Rung FitIsotropic(const SpecularView& view, const ObjectData& d, const std::vector<Eigen::Vector3d>& Ke,
                  double sigma, const ThresholdTerms& terms, const Rung* seed,
                  const RoomLight* room = nullptr, ObjectData* with_room = nullptr);

// Anisotropic Ward: the direction by a search of its angle about the normal
// (docs/method.md, "Anisotropy direction": sampled every 7.5 degrees over -90..90,
// each with roughness ratios 1 to 8 about the isotropic fit's alpha, rd and
// rs by variable projection; the best error per angle is the curve kept for
// the report); then, at the best angle, both roughnesses on a log grid
// about the best pair (the ratios keep the isotropic fit's geometric mean,
// which a highlight elongated by anisotropy sets too low); then everything
// refined together by Ceres. `seed`, an earlier climb's anisotropic rung of
// this object (or null), is a start too when it fits better than the
// search's best: a re-climb after the diffuse objects were refined then
// starts next to its answer.
Rung FitAnisotropic(const SpecularView& view, const ObjectData& d, const std::vector<Eigen::Vector3d>& Ke,
                    double sigma, const Rung& isotropic, const ThresholdTerms& terms, const Rung* seed);

}  // namespace lumiere
