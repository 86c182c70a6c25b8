// The exposure bracket of a bundle (docs/bundle_format.md, frames.json):
// one frame per shot (different shot ids are different exposures), its
// integer codes and its relative exposure exposure_time_s x analog_gain.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "calib/response_recovery.h"
#include "core/io/bundle.h"

namespace lumiere {

struct BundleBracket {
  Bracket bracket;
  std::vector<size_t> frames;  // bundle.frames index of each exposure
  // exposure_scale / (exposure_time_s x analog_gain): linear value per unit
  // radiance and unit of relative exposure, when frames.json gives
  // exposure_scale for some frame of the bracket (the median over them).
  std::optional<double> scale_per_exposure;
  Warnings warnings;
};

// The bracket of `shots` (empty: every shot). Per shot, the integer-coded
// frame of the most bits (the first of them); float frames carry no codes and
// are left out. Errors (InputError) name frames.json and the field: fewer than
// 2 shots, a frame without exposure_time_s, codes other than 8-bit, a bracket
// whose exposures are all the same, a requested shot that is not there.
BundleBracket LoadBracket(const Bundle& bundle, const std::vector<int>& shots = {});

// The radiance image from an exposure bracket: when the bundle's frames form
// one (two shots or more, 8-bit frames with exposure_time_s, one response,
// no black level or flat field), the shots merged through the frames' own
// response (Debevec's hat weights, black and saturated codes masked;
// docs/radiometry.md). Nullopt otherwise: recovery then reads one frame.
// `description`: the shots, frames, response and pixels saturated in every shot.
std::optional<RadianceImage> MergedRadiance(const Bundle& bundle, nlohmann::json* description);

}  // namespace lumiere
