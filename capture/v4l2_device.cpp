#include "capture/v4l2_device.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>

namespace lumiere {
namespace {

class SystemDevice final : public V4l2Device {
 public:
  ~SystemDevice() override { Close(); }
  int Open(const std::string& path) override {
    fd_ = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    return fd_ < 0 ? -errno : 0;
  }
  int Ioctl(unsigned long request, void* argument) override {
    int r;
    do r = ::ioctl(fd_, request, argument);
    while (r < 0 && errno == EINTR);  // interrupted by a signal: retried
    return r < 0 ? -errno : r;
  }
  void* Mmap(size_t length, off_t offset) override {
    void* p = ::mmap(nullptr, length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, offset);
    return p == MAP_FAILED ? nullptr : p;
  }
  void Munmap(void* address, size_t length) override { ::munmap(address, length); }
  int Poll(int timeout_ms) override {
    pollfd p{fd_, POLLIN | POLLPRI, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    if (r < 0) return -errno;
    if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL))) return -ENODEV;
    return r;
  }
  void Close() override {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

}  // namespace

std::unique_ptr<V4l2Device> SystemV4l2Device() { return std::make_unique<SystemDevice>(); }

}  // namespace lumiere
