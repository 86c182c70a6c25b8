// How much each observed object's rd depends on the reflectance assumed for
// the objects recovery could not see (issue 6: "objects not seen still take
// part in the illumination with a documented default"). That default, the
// observed objects' area-weighted mean rd, is a guess: a surface lit mostly
// by unseen ones inherits the guess's error. Measured by two renders with
// the unobserved objects' rd moved by plus and minus `spread` (per channel,
// within [0, 1]): an observed object whose irradiance moves by a relative
// +-r has its rd (photo / irradiance) uncertain by about r x rd.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "core/forward.h"
#include "core/inverse.h"

namespace lumiere {

struct UnobservedSensitivity {
  bool measured = false;
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();
  std::vector<double> rd_error;  // per object (0 where not observed): RMS over channels of rd_c r_c
};

// The spread of a guess: the area-weighted standard deviation of the
// observed objects' rd per channel, how far another surface of this room
// is from their mean. `guessed`: the unobserved objects whose rd is the
// mean (not fitted to the paper). `usable`: recovery's usable pixels.
UnobservedSensitivity MeasureUnobservedSensitivity(const ForwardModel& forward, const DiffuseRecovery& recovery,
                                                   const std::vector<uint8_t>& usable,
                                                   const std::vector<size_t>& guessed);

}  // namespace lumiere
