#include "capture/fake_v4l2_device.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <opencv2/imgcodecs.hpp>

namespace lumiere {

namespace {
constexpr off_t kBufferStride = off_t(1) << 26;  // mmap offsets: index x 64 MiB
}

FakeV4l2Device::FakeV4l2Device(FakeV4l2Config config) : config_(std::move(config)) {
  if (config_.formats.empty())
    config_.formats = {
        {V4L2_PIX_FMT_YUYV, 640, 480}, {V4L2_PIX_FMT_YUYV, 1280, 960}, {V4L2_PIX_FMT_MJPEG, 1280, 960}};
  if (config_.controls.empty())
    config_.controls = {{V4L2_CID_EXPOSURE_AUTO, {0, 3, V4L2_EXPOSURE_APERTURE_PRIORITY}},
                        {V4L2_CID_EXPOSURE_ABSOLUTE, {1, 10000, 100}},
                        {V4L2_CID_GAIN, {0, 255, 32}},
                        {V4L2_CID_AUTO_WHITE_BALANCE, {0, 1, 1}},
                        {V4L2_CID_FOCUS_AUTO, {0, 1, 1}}};
}

int FakeV4l2Device::Open(const std::string& path) {
  if (!config_.devices.count(path)) return -ENOENT;
  if (config_.busy.count(path)) return -EBUSY;
  if (config_.denied.count(path)) return -EACCES;
  open_ = true;
  format_ = config_.formats.front();
  return 0;
}

// VIDIOC_S_FMT.
int FakeV4l2Device::SetFormat(v4l2_format* fmt) {
  if (streaming_ || !buffers_.empty()) return -EBUSY;
  if (fmt->type != V4L2_BUF_TYPE_VIDEO_CAPTURE) return -EINVAL;
  // As drivers do: an unsupported pixel format is replaced, and the size
  // is adjusted to the nearest the format offers.
  std::vector<FakeFormat> same;
  for (const FakeFormat& f : config_.formats)
    if (f.fourcc == fmt->fmt.pix.pixelformat) same.push_back(f);
  if (same.empty())
    for (const FakeFormat& f : config_.formats)
      if (f.fourcc == config_.formats.front().fourcc) same.push_back(f);
  const auto best = std::min_element(same.begin(), same.end(), [&](const FakeFormat& a, const FakeFormat& b) {
    auto d = [&](const FakeFormat& f) {
      return std::abs(f.width - int(fmt->fmt.pix.width)) + std::abs(f.height - int(fmt->fmt.pix.height));
    };
    return d(a) < d(b);
  });
  format_ = *best;
  fmt->fmt.pix.pixelformat = format_.fourcc;
  fmt->fmt.pix.width = uint32_t(format_.width);
  fmt->fmt.pix.height = uint32_t(format_.height);
  fmt->fmt.pix.field = V4L2_FIELD_NONE;
  fmt->fmt.pix.bytesperline = format_.fourcc == V4L2_PIX_FMT_MJPEG ? 0 : uint32_t(format_.width * 2);
  fmt->fmt.pix.sizeimage = uint32_t(format_.width * format_.height * 2);
  return 0;
}

// VIDIOC_DQBUF: the oldest queued buffer, filled with the next frame.
int FakeV4l2Device::Dequeue(v4l2_buffer* b) {
  if (!streaming_) return -EINVAL;
  if (config_.eagain.erase(next_frame_)) return -EAGAIN;
  const auto it = std::find(queued_.begin(), queued_.end(), true);
  if (it == queued_.end()) return -EAGAIN;
  while (config_.gaps.count(next_frame_)) ++next_frame_, ++sequence_;  // frames the driver lost
  b->index = uint32_t(it - queued_.begin());
  queued_[b->index] = false;
  size_t used = 0;
  Fill(&buffers_[b->index], &used);
  b->bytesused = uint32_t(used);
  b->sequence = sequence_++;
  b->flags = 0;
  const double t = next_frame_ / config_.fps;
  b->timestamp.tv_sec = long(t);
  b->timestamp.tv_usec = long((t - long(t)) * 1e6);
  ++next_frame_;
  ++delivered_;
  return 0;
}

int FakeV4l2Device::Ioctl(unsigned long request, void* argument) {
  if (!open_) return -EBADF;
  if (config_.vanish_at >= 0 && next_frame_ >= config_.vanish_at) return -ENODEV;
  switch (request) {
    case VIDIOC_QUERYCAP: {
      auto* cap = static_cast<v4l2_capability*>(argument);
      std::memset(cap, 0, sizeof *cap);
      std::strcpy(reinterpret_cast<char*>(cap->driver), "fake");
      std::strcpy(reinterpret_cast<char*>(cap->card), "lumiere fake camera");
      cap->device_caps = V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING;
      cap->capabilities = cap->device_caps | V4L2_CAP_DEVICE_CAPS;
      return 0;
    }
    case VIDIOC_S_FMT:
      return SetFormat(static_cast<v4l2_format*>(argument));
    case VIDIOC_QUERYCTRL: {
      auto* q = static_cast<v4l2_queryctrl*>(argument);
      const auto it = config_.controls.find(q->id);
      if (it == config_.controls.end()) return -EINVAL;
      q->minimum = it->second.minimum;
      q->maximum = it->second.maximum;
      q->step = 1;
      q->default_value = it->second.value;
      q->flags = 0;
      return 0;
    }
    case VIDIOC_S_CTRL:
    case VIDIOC_G_CTRL: {
      auto* c = static_cast<v4l2_control*>(argument);
      const auto it = config_.controls.find(c->id);
      if (it == config_.controls.end()) return -EINVAL;
      if (request == VIDIOC_G_CTRL) {
        c->value = it->second.value;
        return 0;
      }
      if (c->value < it->second.minimum || c->value > it->second.maximum) return -ERANGE;
      it->second.value = c->value;
      return 0;
    }
    case VIDIOC_REQBUFS: {
      auto* r = static_cast<v4l2_requestbuffers*>(argument);
      if (r->memory != V4L2_MEMORY_MMAP) return -EINVAL;
      if (streaming_) return -EBUSY;
      const uint32_t count = std::min<uint32_t>(r->count, 8);
      buffers_.assign(count, std::vector<uint8_t>(size_t(format_.width) * format_.height * 2));
      queued_.assign(count, false);
      r->count = count;
      return 0;
    }
    case VIDIOC_QUERYBUF:
    case VIDIOC_QBUF: {
      auto* b = static_cast<v4l2_buffer*>(argument);
      if (b->index >= buffers_.size()) return -EINVAL;
      if (request == VIDIOC_QUERYBUF) {
        b->length = uint32_t(buffers_[b->index].size());
        b->m.offset = uint32_t(b->index * kBufferStride);
        return 0;
      }
      if (queued_[b->index]) return -EINVAL;
      queued_[b->index] = true;
      return 0;
    }
    case VIDIOC_DQBUF:
      return Dequeue(static_cast<v4l2_buffer*>(argument));
    case VIDIOC_STREAMON:
      if (buffers_.empty()) return -EINVAL;
      streaming_ = true;
      ++streamons_;
      return 0;
    case VIDIOC_STREAMOFF:
      streaming_ = false;
      std::fill(queued_.begin(), queued_.end(), false);  // STREAMOFF dequeues every buffer
      return 0;
    default:
      return -ENOTTY;
  }
}

void* FakeV4l2Device::Mmap(size_t length, off_t offset) {
  const size_t index = size_t(offset / kBufferStride);
  if (index >= buffers_.size() || length > buffers_[index].size()) return nullptr;
  return buffers_[index].data();
}

int FakeV4l2Device::Poll(int timeout_ms) {
  if (config_.vanish_at >= 0 && next_frame_ >= config_.vanish_at) return -ENODEV;
  if (!streaming_) return -EINVAL;
  if (config_.timeouts.erase(next_frame_)) return 0;
  return std::find(queued_.begin(), queued_.end(), true) != queued_.end() ? 1 : 0;
}

void FakeV4l2Device::Fill(std::vector<uint8_t>* buffer, size_t* bytes_used) const {
  // Grey level ~ exposure (100 us units) x gain / 32, mid-grey at the defaults.
  const double exposure = config_.controls.at(V4L2_CID_EXPOSURE_ABSOLUTE).value;
  const double gain = config_.controls.at(V4L2_CID_GAIN).value;
  const double level = std::clamp(0.25 * exposure / 100.0 * gain / 32.0, 0.0, 1.0);
  const uint8_t Y = uint8_t(std::lround(16 + 219 * level));
  if (format_.fourcc == V4L2_PIX_FMT_MJPEG) {
    const cv::Mat grey(format_.height, format_.width, CV_8UC1, cv::Scalar(std::lround(255 * level)));
    std::vector<uint8_t> jpeg;
    cv::imencode(".jpg", grey, jpeg);
    std::copy(jpeg.begin(), jpeg.end(), buffer->begin());
    *bytes_used = jpeg.size();
    return;
  }
  for (size_t i = 0; i + 3 < buffer->size(); i += 4) {
    (*buffer)[i] = Y, (*buffer)[i + 1] = 128, (*buffer)[i + 2] = Y, (*buffer)[i + 3] = 128;
  }
  *bytes_used = size_t(format_.width) * format_.height * 2;
}

}  // namespace lumiere
