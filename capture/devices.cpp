#include "capture/devices.h"

#include <linux/videodev2.h>

#include <algorithm>
#include <filesystem>

#include "capture/replay_source.h"
#include "capture/v4l2_device.h"
#include "capture/v4l2_source.h"
#ifdef LUMIERE_HAVE_LIBCAMERA
#include "capture/libcamera_source.h"
#endif

namespace lumiere {

nlohmann::json ListCameras() {
  nlohmann::json v4l2 = nlohmann::json::array();
  std::vector<std::filesystem::path> nodes;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec))
    if (entry.path().filename().string().rfind("video", 0) == 0) nodes.push_back(entry.path());
  std::sort(nodes.begin(), nodes.end());
  for (const auto& node : nodes) {
    auto device = SystemV4l2Device();
    if (device->Open(node.string()) < 0) continue;
    v4l2_capability cap{};
    if (device->Ioctl(VIDIOC_QUERYCAP, &cap) < 0) continue;
    const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) continue;
    nlohmann::json formats = nlohmann::json::array(), controls = nlohmann::json::array();
    for (uint32_t i = 0;; ++i) {
      v4l2_fmtdesc fmt{};
      fmt.index = i;
      fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      if (device->Ioctl(VIDIOC_ENUM_FMT, &fmt) < 0) break;
      formats.push_back(FourCC(fmt.pixelformat));
    }
    v4l2_queryctrl q{};
    q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
    while (device->Ioctl(VIDIOC_QUERYCTRL, &q) == 0) {
      if (!(q.flags & V4L2_CTRL_FLAG_DISABLED) && q.type != V4L2_CTRL_TYPE_CTRL_CLASS)
        controls.push_back(
            {{"name", reinterpret_cast<const char*>(q.name)}, {"min", q.minimum}, {"max", q.maximum}});
      q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
    }
    v4l2.push_back({{"node", node.string()},
                    {"card", reinterpret_cast<const char*>(cap.card)},
                    {"driver", reinterpret_cast<const char*>(cap.driver)},
                    {"formats", formats},
                    {"controls", controls}});
  }
  nlohmann::json doc = {{"v4l2", v4l2}};
#ifdef LUMIERE_HAVE_LIBCAMERA
  nlohmann::json libcamera = nlohmann::json::array();
  const auto cameras = ListLibcameraCameras();
  for (size_t i = 0; i < cameras.size(); ++i)
    libcamera.push_back({{"source", "libcamera:" + std::to_string(i)},
                         {"id", cameras[i].id},
                         {"model", cameras[i].model},
                         {"formats", cameras[i].formats},
                         {"controls", cameras[i].controls}});
  doc["libcamera"] = libcamera;
#endif
  return doc;
}

void CheckSourceSpec(const std::string& s) {
  if (s.rfind("v4l2:", 0) == 0 || s.rfind("replay:", 0) == 0) return;
#ifdef LUMIERE_HAVE_LIBCAMERA
  if (s.rfind("libcamera:", 0) == 0) return;
  throw CaptureError("--source '" + s + "': expected v4l2:/dev/videoN, libcamera:N or replay:BUNDLE",
                     CaptureFailure::kRequest);
#else
  throw CaptureError("--source '" + s + "': expected v4l2:/dev/videoN or replay:BUNDLE" +
                         (s.rfind("libcamera:", 0) == 0 ? " (this lumiere was built without libcamera)" : ""),
                     CaptureFailure::kRequest);
#endif
}

std::unique_ptr<FrameSource> OpenFrameSource(const std::string& s, int width, bool realtime) {
  CheckSourceSpec(s);
  if (s.rfind("v4l2:", 0) == 0) {
    V4l2Options v4l2;
    v4l2.width = width;
    v4l2.height = width * 3 / 4;
    return std::make_unique<V4l2Source>(SystemV4l2Device(), s.substr(5), v4l2);
  }
  if (s.rfind("replay:", 0) == 0) return std::make_unique<ReplaySource>(s.substr(7), realtime);
#ifdef LUMIERE_HAVE_LIBCAMERA
  LibcameraOptions libcamera;
  libcamera.width = width;
  libcamera.height = width * 3 / 4;
  return OpenLibcameraSource(s.substr(10), libcamera);
#else
  throw std::logic_error("CheckSourceSpec let '" + s + "' through");
#endif
}

}  // namespace lumiere
