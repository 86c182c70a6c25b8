// `lumiere capture --source v4l2:/dev/videoN | libcamera:N | replay:DIR
// --out BUNDLE [--then recover]` and `lumiere devices`.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <linux/videodev2.h>

#include "app/commands.h"
#include "app/recover.h"
#include "capture/capture_session.h"
#ifdef LUMIERE_HAVE_LIBCAMERA
#include "capture/libcamera_source.h"
#endif
#include "capture/replay_source.h"
#include "capture/v4l2_source.h"

namespace lumiere {
namespace {

std::vector<double> ParseStops(const std::string& text) {
  std::vector<double> stops;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    try {
      size_t used = 0;
      stops.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw CaptureError("--bracket: '" + item + "' is not a number of stops (e.g. --bracket -2,-1,0,1,2)", 2);
    }
  }
  return stops;
}

}  // namespace

CommandRun AddCaptureCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  struct Options {
    std::string source, out, bracket, scene, then;
    CaptureOptions capture;
    double exposure_us = 0, gain = -1;
    bool realtime = false;
    int frames = -1;
    int width = 1280, height = 960;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("capture", "Capture (or replay) frames into a bundle");
#ifdef LUMIERE_HAVE_LIBCAMERA
  command->add_option("--source", options->source, "v4l2:/dev/videoN, libcamera:N (index or id), or replay:BUNDLE")
      ->required();
#else
  command->add_option("--source", options->source, "v4l2:/dev/videoN, or replay:BUNDLE")->required();
#endif
  command->add_option("--out", options->out, "The bundle to write (written whole, or not at all)")->required();
  command->add_option("--frames", options->frames, "Frames per exposure (default: 1 from a camera, all from a replay)");
  command->add_option("--exposure-us", options->exposure_us, "Manual exposure, microseconds (auto-exposure off)");
  command->add_option("--gain", options->gain, "Analogue gain, in the device's units");
  command->add_option("--bracket", options->bracket, "Exposure bracket in stops around --exposure-us, e.g. -2,-1,0,1,2");
  command->add_option("--scene", options->scene, "Take scene.obj, scene.mtl, tags.json, camera.json, groups.json from this folder");
  command->add_option("--size", options->width, "Width asked of a camera (height 3/4 of it)")->capture_default_str();
  command->add_option("--then", options->then,
                      "recover: then register and recover the new bundle into BUNDLE/out (the on-device flow)")
      ->check(CLI::IsMember({"recover"}));
  command->add_flag("--realtime", options->realtime, "Replay at the recorded timing, not as fast as possible");
  command->add_option("--timeout-ms", options->capture.timeout_ms, "Frame timeout")->capture_default_str();
  return [options, interrupted] {
    if (options->exposure_us > 0) options->capture.exposure_us = options->exposure_us;
    if (options->gain >= 0) options->capture.gain = options->gain;
    if (!options->bracket.empty()) options->capture.bracket_stops = ParseStops(options->bracket);
    if (!options->scene.empty()) options->capture.scene = options->scene;
    if (!options->then.empty() && options->scene.empty())
      throw CaptureError("--then recover needs the room's model: give --scene DIR (scene.obj, scene.mtl, tags.json, "
                         "camera.json)", 2);
    const std::string& s = options->source;
    std::unique_ptr<FrameSource> source;
    options->capture.frames = options->frames >= 0 ? options->frames : s.rfind("replay:", 0) == 0 ? 0 : 1;
    if (s.rfind("v4l2:", 0) == 0) {
      V4l2Options v4l2;
      v4l2.width = options->width;
      v4l2.height = options->width * 3 / 4;
      source = std::make_unique<V4l2Source>(SystemV4l2Device(), s.substr(5), v4l2);
#ifdef LUMIERE_HAVE_LIBCAMERA
    } else if (s.rfind("libcamera:", 0) == 0) {
      LibcameraOptions libcamera;
      libcamera.width = options->width;
      libcamera.height = options->width * 3 / 4;
      source = std::make_unique<LibcameraSource>(s.substr(10), libcamera);
#endif
    } else if (s.rfind("replay:", 0) == 0) {
      source = std::make_unique<ReplaySource>(s.substr(7), options->realtime);
    } else {
#ifdef LUMIERE_HAVE_LIBCAMERA
      throw CaptureError("--source '" + s + "': expected v4l2:/dev/videoN, libcamera:N or replay:BUNDLE", 2);
#else
      throw CaptureError("--source '" + s + "': expected v4l2:/dev/videoN or replay:BUNDLE" +
                             (s.rfind("libcamera:", 0) == 0 ? " (this lumiere was built without libcamera)" : ""),
                         2);
#endif
    }
    const CaptureSummary summary = RunCapture(*source, options->capture, options->out, interrupted);
    const std::string device = source->Device();
    source.reset();  // the camera is free before the long work
    std::cout << "captured " << summary.frames << " frame(s) from " << device << " in " << summary.seconds
              << " s (" << summary.frames / std::max(summary.seconds, 1e-9) << " frames/s), " << summary.dropped
              << " dropped" << (summary.ended.empty() ? "" : "; the source ended: " + summary.ended) << "; wrote "
              << options->out << "\n";
    if (options->then.empty()) return 0;
    // The on-device flow: the bundle just written, registered and recovered.
    RecoverSettings recover;
    recover.bundle = options->out;
    recover.out = (std::filesystem::path(options->out) / "out").string();
    return RunRecover(recover, interrupted);
  };
}

CommandRun AddDevicesCommand(CLI::App& app) {
#ifdef LUMIERE_HAVE_LIBCAMERA
  CLI::App* command =
      app.add_subcommand("devices", "List the V4L2 and libcamera cameras with their formats and controls");
#else
  CLI::App* command = app.add_subcommand("devices", "List the V4L2 cameras with their formats and controls");
#endif
  (void)command;
  return [] {
    int found = 0;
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
      ++found;
      std::cout << node.string() << ": " << reinterpret_cast<const char*>(cap.card) << " ("
                << reinterpret_cast<const char*>(cap.driver) << ")\n  formats:";
      for (uint32_t i = 0;; ++i) {
        v4l2_fmtdesc fmt{};
        fmt.index = i;
        fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (device->Ioctl(VIDIOC_ENUM_FMT, &fmt) < 0) break;
        std::cout << " " << FourCC(fmt.pixelformat);
      }
      std::cout << "\n  controls:";
      v4l2_queryctrl q{};
      q.id = V4L2_CTRL_FLAG_NEXT_CTRL;
      while (device->Ioctl(VIDIOC_QUERYCTRL, &q) == 0) {
        if (!(q.flags & V4L2_CTRL_FLAG_DISABLED) && q.type != V4L2_CTRL_TYPE_CTRL_CLASS)
          std::cout << " " << reinterpret_cast<const char*>(q.name) << " [" << q.minimum << ", " << q.maximum << "]";
        q.id |= V4L2_CTRL_FLAG_NEXT_CTRL;
      }
      std::cout << "\n";
    }
    if (!found) std::cout << "no V4L2 capture device found\n";
#ifdef LUMIERE_HAVE_LIBCAMERA
    const auto cameras = ListLibcameraCameras();
    for (size_t i = 0; i < cameras.size(); ++i) {
      const LibcameraCameraInfo& c = cameras[i];
      std::cout << "libcamera:" << i << ": " << c.id << (c.model.empty() ? "" : " (" + c.model + ")") << "\n  formats:";
      for (const auto& f : c.formats) std::cout << " " << f;
      std::cout << "\n  controls:";
      for (const auto& control : c.controls) std::cout << " " << control;
      std::cout << "\n";
    }
    if (cameras.empty()) std::cout << "no libcamera camera found\n";
#endif
    return 0;
  };
}

}  // namespace lumiere
