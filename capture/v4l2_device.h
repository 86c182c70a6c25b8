// The V4L2 ioctl boundary: everything the V4L2 source asks of the kernel
// goes through this interface, so the same capture code runs against the
// real device (SystemV4l2Device) and against a driver model in tests
// (FakeV4l2Device, capture/fake_v4l2_device.h).
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>

namespace lumiere {

class V4l2Device {
 public:
  virtual ~V4l2Device() = default;
  // Each returns 0 (or a count) on success and -errno on failure.
  virtual int Open(const std::string& path) = 0;
  virtual int Ioctl(unsigned long request, void* argument) = 0;
  virtual void* Mmap(size_t length, off_t offset) = 0;  // nullptr on failure
  virtual void Munmap(void* address, size_t length) = 0;
  // Waits until a buffer can be dequeued: 1 ready, 0 timeout, -errno.
  virtual int Poll(int timeout_ms) = 0;
  virtual void Close() = 0;
};

// The kernel's V4L2 (open, ioctl, mmap, poll on a /dev/video* node).
std::unique_ptr<V4l2Device> SystemV4l2Device();

}  // namespace lumiere
