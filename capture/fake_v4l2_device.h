// A V4L2 driver model for tests (there is no camera and no vivid module on
// these machines): it follows the V4L2 specification closely enough for the
// real capture code to run against it: format adjustment (and substitution
// when a format is not offered), control ranges, the mmap buffer queue,
// EAGAIN when nothing is queued, and scripted timeouts, sequence gaps and
// ENODEV mid-stream. The picture is a flat grey whose level follows
// exposure x gain, so tests can see that a control took effect.
#pragma once

#include <map>
#include <set>
#include <string>
#include <vector>

#include "capture/v4l2_device.h"

struct v4l2_format;
struct v4l2_buffer;

namespace lumiere {

struct FakeFormat {
  uint32_t fourcc;
  int width, height;
};

struct FakeControl {
  int32_t minimum, maximum, value;
};

struct FakeV4l2Config {
  std::set<std::string> devices = {"/dev/video0"};
  std::set<std::string> busy;
  std::set<std::string> denied;
  std::vector<FakeFormat> formats;           // default: YUYV 640x480 and 1280x960, MJPEG 1280x960
  std::map<uint32_t, FakeControl> controls;  // default: exposure auto/absolute, gain, AWB, focus
  // Scripted events, by the index of the frame about to be delivered.
  std::set<int> timeouts;  // Poll() times out (once) before this frame
  std::set<int> gaps;      // the driver drops this frame (a sequence gap)
  std::set<int> eagain;    // DQBUF says EAGAIN (once) before this frame
  int vanish_at = -1;      // ENODEV from this frame on
  double fps = 60;
};

class FakeV4l2Device final : public V4l2Device {
 public:
  explicit FakeV4l2Device(FakeV4l2Config config = {});
  int Open(const std::string& path) override;
  int Ioctl(unsigned long request, void* argument) override;
  void* Mmap(size_t length, off_t offset) override;
  void Munmap(void*, size_t) override {}
  int Poll(int timeout_ms) override;
  void Close() override { open_ = false; }

  int delivered() const { return delivered_; }
  int restarts() const { return streamons_ - 1; }

 private:
  int SetFormat(v4l2_format* fmt);
  int Dequeue(v4l2_buffer* b);
  void Fill(std::vector<uint8_t>* buffer, size_t* bytes_used) const;
  FakeV4l2Config config_;
  bool open_ = false, streaming_ = false;
  FakeFormat format_{};
  std::vector<std::vector<uint8_t>> buffers_;
  std::vector<bool> queued_;
  int next_frame_ = 0, delivered_ = 0, streamons_ = 0;
  uint32_t sequence_ = 0;
};

}  // namespace lumiere
