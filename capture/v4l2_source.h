// A V4L2 camera as a FrameSource: capabilities, format negotiation (YUYV,
// MJPEG, RGB24, GREY; what the driver set is read back), mmap streaming with
// REQBUFS / QBUF / DQBUF, poll with a timeout (EINTR retried), sequence
// numbers (gaps counted as dropped frames), manual exposure and gain by
// control id, recovery from a timeout by restarting the stream, and a clean
// end when the device vanishes (ENODEV).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "capture/frame_source.h"
#include "capture/v4l2_device.h"

namespace lumiere {

struct V4l2Options {
  int width = 1280;  // asked for; the driver may adjust (read back)
  int height = 960;
  int buffers = 4;
  int restarts = 1;  // stream restarts after a timeout before giving up
  // Frames dropped after an exposure change (V4L2 gives no per-frame
  // confirmation): 3 covers the pipeline depth of UVC cameras, which apply
  // a control one or two frames late.
  int settle_frames = 3;
};

class V4l2Source final : public FrameSource {
 public:
  V4l2Source(std::unique_ptr<V4l2Device> device, std::string path, const V4l2Options& options = {});
  ~V4l2Source() override;

  ExposureSettings Configure(const ExposureSettings& settings) override;
  void Start() override;
  std::optional<CapturedFrame> Next(int timeout_ms) override;
  void Stop() override;
  std::string Device() const override { return path_ + " (" + card_ + ")"; }
  std::string Ended() const override { return ended_; }
  uint64_t Dropped() const override { return dropped_; }
  int SettleFrames() const override { return options_.settle_frames; }

  uint32_t pixel_format() const { return pixel_format_; }
  int width() const { return width_; }
  int height() const { return height_; }

 private:
  struct Buffer {
    void* start = nullptr;
    size_t length = 0;
  };
  [[noreturn]] void Fail(const std::string& what, int error) const;
  int SetControl(uint32_t id, int32_t value, bool required, const char* name);
  void MapBuffers();
  void UnmapBuffers();
  void Restart();
  CapturedFrame Convert(const Buffer& buffer, size_t bytes_used) const;

  std::unique_ptr<V4l2Device> device_;
  std::string path_, card_;
  V4l2Options options_;
  uint32_t pixel_format_ = 0;
  int width_ = 0, height_ = 0, bytes_per_line_ = 0;
  std::vector<Buffer> buffers_;
  bool streaming_ = false;
  bool have_sequence_ = false;
  uint32_t last_sequence_ = 0;
  uint64_t dropped_ = 0;
  std::string ended_;
  ExposureSettings applied_;
};

// "YUYV", "MJPG", ...
std::string FourCC(uint32_t code);

}  // namespace lumiere
