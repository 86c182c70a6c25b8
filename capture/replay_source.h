// Replay of a recorded bundle as a FrameSource: its frames in order, as
// their files are (no re-encoding), with their recorded metadata; as fast as
// possible, or at the recorded timing (timestamps) when `realtime`. With
// `decode`, each frame also comes decoded (CapturedFrame::rgb, normalised as
// the spec says), for a consumer in the same process.
#pragma once

#include <chrono>
#include <memory>

#include "capture/frame_source.h"
#include "core/io/bundle.h"

namespace lumiere {

class ReplaySource final : public FrameSource {
 public:
  ReplaySource(const std::filesystem::path& bundle, bool realtime, bool decode = false);
  ExposureSettings Configure(const ExposureSettings& settings) override { return settings; }
  void Start() override;
  std::optional<CapturedFrame> Next(int timeout_ms) override;
  void Stop() override {}
  std::string Device() const override { return "replay:" + bundle_.root.string(); }
  std::string Ended() const override { return next_ >= bundle_.frames.size() ? "all frames replayed" : ""; }

 private:
  Bundle bundle_;
  bool realtime_;
  bool decode_;
  size_t next_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::optional<double> first_timestamp_;
};

}  // namespace lumiere
