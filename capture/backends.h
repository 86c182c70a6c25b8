// The camera back ends this build of lumiere_capture has: V4L2 (through
// libv4l2) always, libcamera when it was found at build time.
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
