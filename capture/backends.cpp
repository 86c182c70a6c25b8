#include "capture/backends.h"

#ifdef LUMIERE_HAVE_LIBCAMERA
#include "capture/libcamera_source.h"
#endif

namespace lumiere {

std::vector<CaptureBackend> CaptureBackends() {
  std::vector<CaptureBackend> out;
  out.push_back({"v4l2", "libv4l2", LUMIERE_V4L2_VERSION, true});
#ifdef LUMIERE_HAVE_LIBCAMERA
  // The version of the libcamera actually loaded, not the one built against
  // (its module loaded here: "absent" with the reason when it cannot be).
  std::string version;
  try {
    version = LibcameraVersion();
  } catch (const std::exception& e) {
    version = std::string("absent: ") + e.what();
  }
  out.push_back({"libcamera", "libcamera", version, true});
#else
  out.push_back({"libcamera", "libcamera", "absent", false});
#endif
  return out;
}

}  // namespace lumiere
