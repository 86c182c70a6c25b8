#include "capture/exposure_confirmation.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace lumiere {

void ExposureConfirmation::Expect(std::optional<double> exposure_us, std::optional<double> gain) {
  exposure_us_ = exposure_us;
  gain_ = gain;
  pending_ = exposure_us || gain;
  waited_ = 0;
}

bool ExposureConfirmation::Matches(double asked, double reported, double relative, double absolute) const {
  return std::abs(reported - asked) <= std::max(relative * asked, absolute);
}

bool ExposureConfirmation::Confirms(std::optional<double> reported_us, std::optional<double> reported_gain,
                                    int fallback_frames) {
  if (!pending_) return true;
  ++waited_;
  const bool unreported = (exposure_us_ && !reported_us) || (gain_ && !reported_gain);
  bool ok;
  if (unreported) {
    ok = waited_ > fallback_frames;  // no way to know: wait the documented number of frames
  } else {
    ok = (!exposure_us_ ||
          Matches(*exposure_us_, *reported_us, tolerance_.exposure_relative, tolerance_.exposure_us)) &&
         (!gain_ || Matches(*gain_, *reported_gain, tolerance_.gain_relative, 0.0));
  }
  if (ok) pending_ = false;
  return ok;
}

std::string ExposureConfirmation::Describe(std::optional<double> reported_us,
                                           std::optional<double> reported_gain) const {
  std::ostringstream s;
  auto value = [&](const std::optional<double>& v, const char* unit) {
    if (v)
      s << *v << unit;
    else
      s << "(not reported)";
  };
  s << "asked";
  if (exposure_us_) s << " " << *exposure_us_ << " us";
  if (gain_) s << " gain " << *gain_;
  s << "; the camera reports ";
  value(reported_us, " us");
  s << ", gain ";
  value(reported_gain, "");
  s << " after " << waited_ << " frames";
  return s.str();
}

}  // namespace lumiere
