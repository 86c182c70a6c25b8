// The service's live preview: one thread takes frames from the source,
// encodes each as a JPEG once (whatever the number of viewers), detects the
// tags on it and judges whether a capture from here would register well.
// Viewers wait for the next frame (MJPEG stream, snapshot, tags).
#pragma once
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "calib/tag_detector.h"
#include "core/io/bundle.h"
#include "service/jpeg.h"

namespace lumiere {

// Where preview frames come from.
class PreviewInput {
 public:
  virtual ~PreviewInput() = default;
  // The next frame, waiting at most `timeout_ms`; nullopt when none came.
  // A camera's MJPEG frame comes as `jpeg` (then `rgb` is empty).
  struct Frame {
    Rgb8 rgb;
    std::string jpeg;
    int source_frame = -1;  // the replayed bundle's frame, -1 from a camera
  };
  virtual std::optional<Frame> Next(int timeout_ms) = 0;
  virtual std::string Name() const = 0;
  // Whether the input holds a camera that a capture needs (Preview::Pause
  // then releases it).
  virtual bool HoldsCamera() const = 0;
  virtual void Open() {}
  virtual void Close() {}
};

// A recorded bundle's frames, looped, each one changed as a camera's would
// be: sensor noise (uniform, +-2 codes) and a shift of 0-2 pixels, so that
// every frame is encoded and its tags detected afresh. `fps`: the pace.
std::unique_ptr<PreviewInput> ReplayPreview(const std::filesystem::path& bundle, double fps);
// A camera (capture/devices.h's --source spec), opened with auto-exposure
// as the device has it.
std::unique_ptr<PreviewInput> DevicePreview(const std::string& spec, int width);

// What the tags on one frame say about a capture from here.
struct TagLayout {
  std::optional<TagSet> tags;
  std::optional<Camera> camera;
};
TagLayout ReadTagLayout(const std::filesystem::path& scene_dir);
// {"tags": [{id, corners, known}], "verdict": {"ok", "line", "tags_used",
// "rotation_sigma_deg", "position_sigma_mm", "clipped_fraction", ...}}.
nlohmann::json JudgeFrame(const GreyImage& grey, const std::vector<TagDetection>& detections,
                          const TagLayout& layout);

struct PreviewFrame {
  uint64_t sequence = 0;
  std::string jpeg;
  int width = 0, height = 0;
  double time_s = 0;  // seconds since the preview started
  nlohmann::json tags;
  double detect_ms = 0;   // detection and verdict, this frame
  int source_frame = -1;  // the replayed bundle's frame it was made from, -1 from a camera
};

class Preview {
 public:
  Preview(std::unique_ptr<PreviewInput> input, TagLayout layout);
  ~Preview();
  Preview(const Preview&) = delete;
  Preview& operator=(const Preview&) = delete;
  void Start();
  void Stop();
  // The newest frame (null before the first).
  std::shared_ptr<const PreviewFrame> Latest() const;
  // The first frame newer than `sequence`, waiting up to `timeout`; null on
  // timeout or once the preview stops.
  std::shared_ptr<const PreviewFrame> WaitNewer(uint64_t sequence, std::chrono::milliseconds timeout) const;
  // A capture takes the camera: Pause closes it (and waits until it is
  // closed) when the input holds one; Resume opens it again.
  void Pause();
  void Resume();
  void SetLayout(TagLayout layout);
  std::string InputName() const { return input_->Name(); }
  bool HoldsCamera() const { return input_->HoldsCamera(); }
  // Frames shown and frames that failed (a device error), since the start.
  uint64_t frames() const { return frames_; }
  std::string last_error() const;

 private:
  void Loop();
  std::shared_ptr<const PreviewFrame> Process(PreviewInput::Frame frame);

  std::unique_ptr<PreviewInput> input_;
  std::unique_ptr<TagDetector> detector_;  // the loop's, made again when the family changes
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::shared_ptr<const PreviewFrame> latest_;
  TagLayout layout_;
  std::string last_error_;
  bool paused_ = false, closed_ = false;
  std::atomic<bool> running_{false};
  std::atomic<uint64_t> frames_{0};
  std::chrono::steady_clock::time_point start_;
  std::thread thread_;
};

}  // namespace lumiere
