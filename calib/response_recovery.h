// A camera's response recovered from an exposure bracket, and the bracket
// merged into one radiance image (Debevec & Malik, "Recovering High Dynamic
// Range Radiance Maps from Photographs", SIGGRAPH 1997, section 2.1 and
// equation 6). docs/radiometry.md gives the choices and the measured errors.
//
// Notation (the paper's): Z_ij is the code of sample pixel i in exposure j,
// dt_j the exposure's relative length (exposure_time_s x analog_gain), E_i the
// pixel's irradiance, g = ln f^-1 the log of the code-to-linear map, so that
// g(Z_ij) = ln E_i + ln dt_j for every measurement that is neither black nor
// saturated.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/io/image.h"

namespace lumiere {

struct ResponseRecoveryOptions {
  // Smoothness weight: the rows lambda * w(z) * sqrt(M / 256) * g''(z) = 0,
  // M the number of data rows, so that lambda weighs the curvature of g
  // against the average data row of one code, whatever the sample count.
  double lambda = 10;
  // Pixels sampled per channel (Debevec & Malik need N (P - 1) > 255 for P
  // exposures; 400 gives 1600 equations with 5 exposures).
  int samples = 400;
  // Codes <= black_margin are black and codes >= max_code - saturation_margin
  // saturated (per frame, per channel): never used as measurements.
  int black_margin = 3;
  int saturation_margin = 3;
  int bits = 8;  // the codes' bit depth; only 8 is supported (the dense table)

  // Throws std::invalid_argument naming the option.
  void Check() const;
  int MaxCode() const { return (1 << bits) - 1; }
  int BlackCode() const { return black_margin; }                        // highest black code
  int SaturationCode() const { return MaxCode() - saturation_margin; }  // lowest saturated code
  bool Usable(int code) const { return code > BlackCode() && code < SaturationCode(); }
};

// One exposure of the bracket: integer codes, RGB interleaved, row 0 on top.
struct Exposure {
  std::vector<uint16_t> codes;   // width * height * 3
  double relative_exposure = 1;  // exposure_time_s x analog_gain (any unit)
};

struct Bracket {
  int width = 0;
  int height = 0;
  std::vector<Exposure> exposures;

  // Throws std::invalid_argument when sizes disagree or exposures are not positive.
  void Check(const ResponseRecoveryOptions& options) const;
};

struct RecoveredResponse {
  int bits = 8;
  int black_code = 3;         // codes <= this were not used
  int saturation_code = 252;  // codes >= this were not used (the response file's field)
  // g(z) = ln(linear value of code z) per channel, normalised so that the top
  // code maps to 1 (g(max) = 0), like the built-in curves (v = 1 -> 1).
  std::array<std::vector<double>, 3> log_linear;
  // Fit: RMS of g(Z_ij) - ln E_i - ln dt_j over the measurements used,
  // weighted by the hat as in the fit, in stops.
  std::array<double, 3> rms_stops{};
  std::array<int, 3> samples{};          // sample pixels used per channel
  std::array<int, 3> measurements{};     // data rows per channel
  std::array<int, 3> monotonic_fixes{};  // codes raised to keep the table non-decreasing
  // The lowest and highest code measured per channel: outside, g is the
  // smoothness term's extrapolation, not a measurement.
  std::array<std::array<int, 2>, 3> measured_codes{};
  double lambda = 0;

  double Linear(int code, int channel) const;
  // The response file of docs/bundle_format.md: {"bits", "channels", "saturation_code"},
  // with the fit under "lumiere" (readers ignore it).
  nlohmann::json ToResponseFile() const;
};

RecoveredResponse RecoverResponse(const Bracket& bracket, const ResponseRecoveryOptions& options);

// The bracket merged: per pixel and channel, the weighted mean over the
// exposures where the code is usable of linear(Z) / dt_j, with Debevec's hat
// weight. Where no exposure is usable, the value is a bound: from the shortest
// exposure when saturated (a lower bound), else from the longest (an upper one).
struct MergedBracket {
  Image radiance;                  // RGB, linear value per unit relative exposure
  std::vector<uint8_t> saturated;  // 1: some channel saturated in every exposure
  std::vector<uint8_t> black;      // 1: some channel black in every exposure (and not saturated)
  size_t saturated_pixels = 0;
  size_t black_pixels = 0;
};

MergedBracket MergeBracket(const Bracket& bracket, const RecoveredResponse& response);

// Debevec's hat weight on codes 0..max_code: z - 0 below the middle, max - z
// above, scaled to 1 at the middle. Zero at 0 and max_code.
double HatWeight(int code, int max_code);

}  // namespace lumiere
