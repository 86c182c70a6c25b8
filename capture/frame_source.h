// Frame sources (docs/architecture.md, after libcamera's `cam`): one interface,
// several implementations (V4L2, replay of a recorded bundle). A capture
// loop asks for frames with a timeout; device errors it can act on are
// CaptureErrors naming the device and what to try.
#pragma once

#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/io/image.h"

namespace lumiere {

// What failed: the camera or the system (a device that is absent, busy or
// gives no frame), or the request, which cannot be met as asked (an option
// outside the camera's range, an unsupported format, a bad --source).
enum class CaptureFailure { kDevice, kRequest };

class CaptureError : public std::runtime_error {
 public:
  explicit CaptureError(const std::string& message, CaptureFailure kind = CaptureFailure::kDevice)
      : std::runtime_error(message), kind_(kind) {}
  CaptureFailure kind() const { return kind_; }

 private:
  CaptureFailure kind_;
};

struct CapturedFrame {
  // The picture: either already encoded (a JPEG from an MJPEG camera, a
  // replayed file) with the extension it needs, or 8-bit RGB pixels.
  std::string encoded;
  std::string extension;  // ".jpg", ".png", ".exr", ... when `encoded` is set
  Image rgb;              // values c / 255 when `encoded` is empty; a decoding replay fills both
  std::string response = "srgb";
  std::optional<double> exposure_scale;
  std::optional<double> exposure_time_s;
  std::optional<double> analog_gain;
  double timestamp_s = 0;
  uint32_t sequence = 0;
  int shot = -1;  // the recorded shot id (replay), -1 when the source has none
};

struct ExposureSettings {
  std::optional<double> exposure_us;
  std::optional<double> gain;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Locks what would change between frames (auto-exposure, auto white
  // balance, autofocus) and applies `settings`; returns what it set, as
  // recorded in frames.json.
  virtual ExposureSettings Configure(const ExposureSettings& settings) = 0;
  virtual void Start() = 0;
  // The next frame, or nullopt when the source has ended (replay exhausted,
  // device gone: ended() then says why).
  virtual std::optional<CapturedFrame> Next(int timeout_ms) = 0;
  virtual void Stop() = 0;
  virtual std::string Device() const = 0;
  virtual std::string Ended() const { return ""; }
  // Frames the device dropped (sequence gaps) so far.
  virtual uint64_t Dropped() const { return 0; }
  // Frames to discard after an exposure change before one shows it.
  virtual int SettleFrames() const { return 0; }
};

}  // namespace lumiere
