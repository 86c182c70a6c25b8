// Knowing when an exposure change has taken effect. libcamera reports, in
// each completed request's metadata, the exposure time and gain the sensor
// actually used; after a change, frames count again only once those match
// what was asked. Sensors quantise exposure to whole lines (tens of
// microseconds) and gain to their register steps, hence the tolerances.
#pragma once

#include <optional>
#include <string>

namespace lumiere {

class ExposureConfirmation {
 public:
  struct Tolerance {
    double exposure_relative = 0.02;  // 2 % ...
    double exposure_us = 100;         // ... or 100 us (a few sensor lines), whichever is larger
    double gain_relative = 0.05;      // gain register steps are coarse at low gain
  };
  explicit ExposureConfirmation(int max_frames = 30) : ExposureConfirmation(max_frames, Tolerance{}) {}
  ExposureConfirmation(int max_frames, Tolerance tolerance)
      : max_frames_(max_frames), tolerance_(tolerance) {}

  // A change was requested: frames are unconfirmed until they show it.
  void Expect(std::optional<double> exposure_us, std::optional<double> gain);
  bool pending() const { return pending_; }

  // One completed frame's metadata (nullopt: the pipeline did not report
  // it). True when the frame shows the expected settings (or when nothing is
  // pending). A setting the metadata does not report cannot be confirmed:
  // after `fallback_frames` such frames it is taken as applied.
  bool Confirms(std::optional<double> reported_us, std::optional<double> reported_gain, int fallback_frames);

  // True once `max_frames` frames have gone by unconfirmed: the camera is not
  // applying the setting (clamped by its frame duration, or ignored).
  bool GaveUp() const { return pending_ && waited_ >= max_frames_; }
  int waited() const { return waited_; }
  // "asked 8000 us, gain 2; the camera reports 6000 us, gain 2" for errors.
  std::string Describe(std::optional<double> reported_us, std::optional<double> reported_gain) const;

 private:
  bool Matches(double asked, double reported, double relative, double absolute) const;

  int max_frames_;
  Tolerance tolerance_;
  bool pending_ = false;
  int waited_ = 0;
  std::optional<double> exposure_us_, gain_;
};

}  // namespace lumiere
