// The camera libraries this build of lumiere_capture links: libv4l2 always
// (the V4L2 frame source uses the kernel's ioctls, v4l2_source.h), libcamera
// when it was found at build time (libcamera_source.h; the version reported
// is the one loaded at run time).
#pragma once

#include <string>
#include <vector>

namespace lumiere {

struct CaptureBackend {
  std::string name;     // "v4l2", "libcamera"
  std::string library;  // the library it uses
  std::string version;  // that library's version, or "absent"
  bool built = false;   // compiled into this lumiere
};

std::vector<CaptureBackend> CaptureBackends();

}  // namespace lumiere
