#include "capture/backends.h"

#ifdef LUMIERE_HAVE_LIBCAMERA
#include <libcamera/camera_manager.h>
#endif

namespace lumiere {

std::vector<CaptureBackend> CaptureBackends() {
  std::vector<CaptureBackend> out;
  out.push_back({"v4l2", "libv4l2", LUMIERE_V4L2_VERSION, true});
#ifdef LUMIERE_HAVE_LIBCAMERA
  // The version of the libcamera actually loaded, not the one built against.
  out.push_back({"libcamera", "libcamera", libcamera::CameraManager::version(), true});
#else
  out.push_back({"libcamera", "libcamera", "absent", false});
#endif
  return out;
}

}  // namespace lumiere
