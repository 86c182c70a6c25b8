#include "capture/v4l2_source.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "capture/pixel_format.h"

namespace lumiere {

std::string FourCC(uint32_t c) {
  return {char(c & 0xff), char((c >> 8) & 0xff), char((c >> 16) & 0xff), char((c >> 24) & 0xff)};
}

namespace {

std::string Hint(int error) {
  switch (error) {
    case ENOENT:
      return "no such device: check the path, and `lumiere devices` for the cameras present";
    case ENODEV:
      return "the device is gone (unplugged?)";
    case EBUSY:
      return "the device is busy: another program is using it (close it, or check `fuser` on the node)";
    case EACCES:
    case EPERM:
      return "permission denied: add the user to the 'video' group, or run with access to the node";
    case EINVAL:
      return "the device refused the request (not a V4L2 capture device, or an unsupported setting)";
    default:
      return std::strerror(error);
  }
}

}  // namespace

void V4l2Source::Fail(const std::string& what, int error) const {
  throw CaptureError(path_ + ": " + what + ": " + Hint(error));
}

V4l2Source::V4l2Source(std::unique_ptr<V4l2Device> device, std::string path, const V4l2Options& options)
    : device_(std::move(device)), path_(std::move(path)), options_(options) {
  if (const int r = device_->Open(path_); r < 0) Fail("cannot open", -r);
  v4l2_capability cap{};
  if (const int r = device_->Ioctl(VIDIOC_QUERYCAP, &cap); r < 0)
    Fail("not a V4L2 device (VIDIOC_QUERYCAP)", -r);
  card_ = reinterpret_cast<const char*>(cap.card);
  const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    throw CaptureError(path_ + " (" + card_ + ") is not a video capture device");
  if (!(caps & V4L2_CAP_STREAMING))
    throw CaptureError(path_ + " (" + card_ + ") does not support streaming I/O (mmap)");
  // Format: the first of ours the driver takes, then what it actually set.
  for (uint32_t wanted : {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_GREY}) {
    v4l2_format fmt{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = uint32_t(options_.width);
    fmt.fmt.pix.height = uint32_t(options_.height);
    fmt.fmt.pix.pixelformat = wanted;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (device_->Ioctl(VIDIOC_S_FMT, &fmt) < 0) continue;
    if (fmt.fmt.pix.pixelformat != wanted) continue;  // the driver substituted another
    pixel_format_ = wanted;
    width_ = int(fmt.fmt.pix.width);
    height_ = int(fmt.fmt.pix.height);
    bytes_per_line_ = int(fmt.fmt.pix.bytesperline);
    break;
  }
  if (!pixel_format_)
    throw CaptureError(
        path_ + " (" + card_ + "): unsupported format: it offers none of YUYV, MJPEG, RGB24, GREY",
        CaptureFailure::kRequest);
}

V4l2Source::~V4l2Source() {
  try {
    Stop();
  } catch (...) {
  }
  device_->Close();
}

int V4l2Source::SetControl(uint32_t id, int32_t value, bool required, const char* name) {
  v4l2_queryctrl query{};
  query.id = id;
  if (device_->Ioctl(VIDIOC_QUERYCTRL, &query) < 0 || (query.flags & V4L2_CTRL_FLAG_DISABLED)) {
    if (required)
      throw CaptureError(path_ + " (" + card_ + "): control not supported: " + name,
                         CaptureFailure::kRequest);
    return 0;
  }
  const int32_t clamped = std::clamp(value, query.minimum, query.maximum);
  if (required && clamped != value)
    throw CaptureError(path_ + " (" + card_ + "): " + name + " " + std::to_string(value) + " is outside [" +
                           std::to_string(query.minimum) + ", " + std::to_string(query.maximum) + "]",
                       CaptureFailure::kRequest);
  v4l2_control control{id, clamped};
  if (const int r = device_->Ioctl(VIDIOC_S_CTRL, &control); r < 0) {
    if (required) Fail(std::string("cannot set ") + name, -r);
    return 0;
  }
  v4l2_control read_back{id, 0};
  if (device_->Ioctl(VIDIOC_G_CTRL, &read_back) == 0) return read_back.value;
  return clamped;
}

ExposureSettings V4l2Source::Configure(const ExposureSettings& settings) {
  // Lock what would change between frames: auto white balance and autofocus
  // off when the camera has them; auto-exposure off when an exposure is asked.
  SetControl(V4L2_CID_AUTO_WHITE_BALANCE, 0, false, "auto white balance");
  SetControl(V4L2_CID_FOCUS_AUTO, 0, false, "autofocus");
  ExposureSettings applied;
  if (settings.exposure_us) {
    SetControl(V4L2_CID_EXPOSURE_AUTO, V4L2_EXPOSURE_MANUAL, true,
               "manual exposure (V4L2_CID_EXPOSURE_AUTO)");
    // V4L2_CID_EXPOSURE_ABSOLUTE is in units of 100 us.
    const int32_t units = int32_t(std::lround(*settings.exposure_us / 100.0));
    const int32_t set =
        SetControl(V4L2_CID_EXPOSURE_ABSOLUTE, units, true, "exposure (V4L2_CID_EXPOSURE_ABSOLUTE)");
    applied.exposure_us = set * 100.0;
  }
  if (settings.gain) {
    const int32_t set =
        SetControl(V4L2_CID_GAIN, int32_t(std::lround(*settings.gain)), true, "gain (V4L2_CID_GAIN)");
    applied.gain = set;
  }
  applied_ = applied;
  return applied;
}

void V4l2Source::MapBuffers() {
  v4l2_requestbuffers request{};
  request.count = uint32_t(options_.buffers);
  request.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  request.memory = V4L2_MEMORY_MMAP;
  if (const int r = device_->Ioctl(VIDIOC_REQBUFS, &request); r < 0)
    Fail("cannot allocate buffers (VIDIOC_REQBUFS)", -r);
  if (request.count < 2)
    throw CaptureError(path_ + ": the driver gave " + std::to_string(request.count) +
                       " buffer(s); 2 are needed");
  buffers_.resize(request.count);
  for (uint32_t i = 0; i < request.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    if (const int r = device_->Ioctl(VIDIOC_QUERYBUF, &b); r < 0) Fail("VIDIOC_QUERYBUF", -r);
    buffers_[i].length = b.length;
    buffers_[i].start = device_->Mmap(b.length, off_t(b.m.offset));
    if (!buffers_[i].start) Fail("cannot map buffer " + std::to_string(i), ENOMEM);
    if (const int r = device_->Ioctl(VIDIOC_QBUF, &b); r < 0) Fail("VIDIOC_QBUF", -r);
  }
}

void V4l2Source::UnmapBuffers() {
  for (Buffer& b : buffers_)
    if (b.start) device_->Munmap(b.start, b.length);
  buffers_.clear();
  v4l2_requestbuffers release{};
  release.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  release.memory = V4L2_MEMORY_MMAP;
  device_->Ioctl(VIDIOC_REQBUFS, &release);  // count 0 frees them
}

void V4l2Source::Start() {
  MapBuffers();
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (const int r = device_->Ioctl(VIDIOC_STREAMON, &type); r < 0)
    Fail("cannot start streaming (VIDIOC_STREAMON)", -r);
  streaming_ = true;
}

void V4l2Source::Stop() {
  if (!streaming_) return;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  device_->Ioctl(VIDIOC_STREAMOFF, &type);
  streaming_ = false;
  UnmapBuffers();
}

void V4l2Source::Restart() {
  Stop();
  Start();
  have_sequence_ = false;
}

std::optional<CapturedFrame> V4l2Source::Next(int timeout_ms) {
  if (!ended_.empty()) return std::nullopt;
  int restarts = 0;
  while (true) {
    const int ready = device_->Poll(timeout_ms);
    if (ready == -EINTR) continue;
    if (ready == -ENODEV) {
      ended_ = "the device vanished (ENODEV)";
      streaming_ = false;
      return std::nullopt;
    }
    if (ready < 0) Fail("poll", -ready);
    if (ready == 0) {  // a timeout: restart the stream, then give up
      if (restarts++ >= options_.restarts)
        throw CaptureError(path_ + " (" + card_ + "): no frame in " + std::to_string(timeout_ms) +
                           " ms, even after " + std::to_string(options_.restarts) + " stream restart(s)");
      Restart();
      continue;
    }
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    const int r = device_->Ioctl(VIDIOC_DQBUF, &b);
    if (r == -EAGAIN || r == -EINTR) continue;  // nothing after all: poll again
    if (r == -ENODEV) {
      ended_ = "the device vanished (ENODEV)";
      streaming_ = false;
      return std::nullopt;
    }
    if (r < 0) Fail("VIDIOC_DQBUF", -r);
    if (b.index >= buffers_.size())
      throw CaptureError(path_ + ": the driver returned buffer " + std::to_string(b.index));
    if (have_sequence_ && b.sequence > last_sequence_ + 1) dropped_ += b.sequence - last_sequence_ - 1;
    have_sequence_ = true;
    last_sequence_ = b.sequence;
    CapturedFrame frame;
    const bool corrupt = (b.flags & V4L2_BUF_FLAG_ERROR) != 0;
    if (!corrupt) frame = Convert(buffers_[b.index], std::min<size_t>(b.bytesused, buffers_[b.index].length));
    frame.sequence = b.sequence;
    frame.timestamp_s = b.timestamp.tv_sec + b.timestamp.tv_usec * 1e-6;
    if (applied_.exposure_us) frame.exposure_time_s = *applied_.exposure_us * 1e-6;
    if (applied_.gain) frame.analog_gain = *applied_.gain;
    if (const int q = device_->Ioctl(VIDIOC_QBUF, &b); q == -ENODEV) {
      ended_ = "the device vanished (ENODEV)";  // this frame is whole; there will be no other
      streaming_ = false;
    } else if (q < 0) {
      Fail("VIDIOC_QBUF", -q);
    }
    if (corrupt) {
      ++dropped_;  // the driver flagged it: not a measurement
      continue;
    }
    return frame;
  }
}

CapturedFrame V4l2Source::Convert(const Buffer& buffer, size_t bytes_used) const {
  CapturedFrame f;
  const auto* src = static_cast<const uint8_t*>(buffer.start);
  if (pixel_format_ == V4L2_PIX_FMT_MJPEG) {
    // MJPEG frames vary in size: bytesused, not the buffer's length.
    f.encoded.assign(reinterpret_cast<const char*>(src), bytes_used);
    f.extension = ".jpg";
    return f;
  }
  const PackedLayout layout = pixel_format_ == V4L2_PIX_FMT_GREY    ? PackedLayout::kGrey
                              : pixel_format_ == V4L2_PIX_FMT_RGB24 ? PackedLayout::kRgb
                                                                    : PackedLayout::kYuyv;
  f.rgb = PackedToRgb(layout, src, bytes_used, width_, height_, bytes_per_line_);
  return f;
}

}  // namespace lumiere
