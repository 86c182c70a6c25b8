// A libcamera camera as a FrameSource (after libcamera's `cam`): the
// CameraManager, a still-capture configuration (RGB888, XRGB8888, BGR888,
// YUYV or MJPEG; what validate() adjusted is read back and used), buffers
// from a FrameBufferAllocator, a ring of requests that the completion
// callback only enqueues, and the controls that lock what would change
// between frames: auto-exposure off with ExposureTime / AnalogueGain (or
// the metered values, locked after the first frames), auto white balance off
// (ColourGains locked at the metered ones), autofocus manual. After an
// exposure change, frames count only once their metadata shows it
// (exposure_confirmation.h). Built only where libcamera was found
// (LUMIERE_HAVE_LIBCAMERA); the header needs no libcamera.
//
// libcamera (with LTTng, GnuTLS, udev...) lives in a module,
// liblumiere_libcamera.so (capture/libcamera_module.h), loaded by the first
// of the functions below: the other commands do not load it at their start
// (it was about a third of the process start of `lumiere render`).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "capture/frame_source.h"

namespace lumiere {

struct LibcameraOptions {
  int width = 1280;  // asked for; validate() may adjust (read back)
  int height = 960;
  // Frames the auto-exposure and auto white balance run for before their
  // values are locked, when no --exposure-us is given.
  int meter_frames = 10;
  // After an exposure change: at most this many frames waiting for the
  // metadata to confirm it ...
  int confirm_frames = 30;
  // ... or, on a pipeline that does not report ExposureTime, this many frames
  // dropped (libcamera's pipelines apply a control 2-3 frames late).
  int fallback_frames = 4;
};

struct LibcameraCameraInfo {
  std::string id;
  std::string model;
  std::vector<std::string> formats;   // "RGB888 640x480-2592x1944", ...
  std::vector<std::string> controls;  // "ExposureTime [14, 66666]", ...
};

// The cameras libcamera sees (an empty list on a machine without one).
std::vector<LibcameraCameraInfo> ListLibcameraCameras();
// A source on `camera`: an index into ListLibcameraCameras() ("0") or a
// camera id. A CaptureError when there is no such camera (or no module).
std::unique_ptr<FrameSource> OpenLibcameraSource(const std::string& camera,
                                                 const LibcameraOptions& options = {});
// The version of the libcamera the module loads.
std::string LibcameraVersion();

// The source itself: inside the module only (libcamera_source.cpp).
class LibcameraSource final : public FrameSource {
 public:
  // `camera`: an index into ListLibcameraCameras() ("0") or a camera id.
  LibcameraSource(const std::string& camera, const LibcameraOptions& options = {});
  ~LibcameraSource() override;

  ExposureSettings Configure(const ExposureSettings& settings) override;
  void Start() override;
  std::optional<CapturedFrame> Next(int timeout_ms) override;
  void Stop() override;
  std::string Device() const override;
  std::string Ended() const override;
  uint64_t Dropped() const override;
  // Confirmation comes from the metadata, inside Next(): nothing to drop blindly.
  int SettleFrames() const override { return 0; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lumiere
