// `lumiere capture --source v4l2:/dev/videoN | libcamera:N | replay:DIR
// --out BUNDLE [--then recover]` and `lumiere devices`.
#include <linux/videodev2.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "app/commands.h"
#include "app/recover.h"
#include "capture/capture_session.h"
#include "cli/output.h"
#ifdef LUMIERE_HAVE_LIBCAMERA
#include "capture/libcamera_source.h"
#endif
#include "capture/replay_source.h"
#include "capture/v4l2_source.h"
#include "core/base/json_field.h"
#include "core/base/text_file.h"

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
      throw CaptureError("--bracket: '" + item + "' is not a number of stops (e.g. --bracket -2,-1,0,1,2)",
                         2);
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
    OutputFlags output;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command = app.add_subcommand("capture", "Capture (or replay) frames into a bundle");
#ifdef LUMIERE_HAVE_LIBCAMERA
  command
      ->add_option("--source", options->source,
                   "v4l2:/dev/videoN, libcamera:N (index or id), or replay:BUNDLE")
      ->required();
#else
  command->add_option("--source", options->source, "v4l2:/dev/videoN, or replay:BUNDLE")->required();
#endif
  command->add_option("--out", options->out, "The bundle to write (written whole, or not at all)")
      ->required();
  command->add_option("--frames", options->frames,
                      "Frames per exposure (default: 1 from a camera, all from a replay)");
  command->add_option("--exposure-us", options->exposure_us,
                      "Manual exposure, microseconds (auto-exposure off)");
  command->add_option("--gain", options->gain, "Analogue gain, in the device's units");
  command->add_option("--bracket", options->bracket,
                      "Exposure bracket in stops around --exposure-us, e.g. -2,-1,0,1,2");
  command->add_option("--scene", options->scene,
                      "Take scene.obj, scene.mtl, tags.json, camera.json, groups.json from this folder");
  command->add_option("--size", options->width, "Width asked of a camera (height 3/4 of it)")
      ->capture_default_str();
  command
      ->add_option("--then", options->then,
                   "recover: then register and recover the new bundle into BUNDLE/out (the on-device flow)")
      ->check(CLI::IsMember({"recover"}));
  command->add_flag("--realtime", options->realtime,
                    "Replay at the recorded timing, not as fast as possible");
  command->add_option("--timeout-ms", options->capture.timeout_ms, "Frame timeout")->capture_default_str();
  AddOutputFlags(
      command, &options->output,
      "Print what was captured as JSON on stdout (with --then recover, the recovered materials.json in it)");
  return [options, interrupted] {
    if (options->exposure_us > 0) options->capture.exposure_us = options->exposure_us;
    if (options->gain >= 0) options->capture.gain = options->gain;
    if (!options->bracket.empty()) options->capture.bracket_stops = ParseStops(options->bracket);
    if (!options->scene.empty()) options->capture.scene = options->scene;
    if (!options->then.empty() && options->scene.empty())
      throw CaptureError(
          "--then recover needs the room's model: give --scene DIR (scene.obj, scene.mtl, tags.json, "
          "camera.json)",
          2);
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
      source = OpenLibcameraSource(s.substr(10), libcamera);
#endif
    } else if (s.rfind("replay:", 0) == 0) {
      source = std::make_unique<ReplaySource>(s.substr(7), options->realtime);
    } else {
#ifdef LUMIERE_HAVE_LIBCAMERA
      throw CaptureError("--source '" + s + "': expected v4l2:/dev/videoN, libcamera:N or replay:BUNDLE", 2);
#else
      throw CaptureError(
          "--source '" + s + "': expected v4l2:/dev/videoN or replay:BUNDLE" +
              (s.rfind("libcamera:", 0) == 0 ? " (this lumiere was built without libcamera)" : ""),
          2);
#endif
    }
    // RunCapture asks `interrupted` once before each frame: the progress line counts them.
    ProgressLine line(options->output.quiet, interrupted);
    const size_t expected =
        options->capture.frames > 0
            ? size_t(options->capture.frames) * std::max<size_t>(1, options->capture.bracket_stops.size())
            : 0;
    size_t taken = 0;
    const CaptureSummary summary = RunCapture(*source, options->capture, options->out, [&] {
      const size_t n = taken++;
      return !line.Count("capture", expected ? std::min(n, expected) : n, expected);
    });
    line.Done();
    const std::string device = source->Device();
    source.reset();  // the camera is free before the long work
    nlohmann::json doc = {
        {"bundle", options->out},
        {"device", device},
        {"frames", summary.frames},
        {"dropped", summary.dropped},
        {"seconds", summary.seconds},
        {"frames_per_second", summary.frames / std::max(summary.seconds, 1e-9)},
        {"ended", summary.ended.empty() ? nlohmann::json(nullptr) : nlohmann::json(summary.ended)},
        {"written", FilesUnder(options->out)}};
    if (options->output.json && options->then.empty()) {
      PrintJson(doc);
      return 0;
    }
    if (options->output.Text())
      std::cout << "captured " << summary.frames << " frame(s) from " << device << " in " << summary.seconds
                << " s (" << summary.frames / std::max(summary.seconds, 1e-9) << " frames/s), "
                << summary.dropped << " dropped"
                << (summary.ended.empty() ? "" : "; the source ended: " + summary.ended) << "; wrote "
                << options->out << "\n";
    if (options->then.empty()) return 0;
    // The on-device flow: the bundle just written, registered and recovered.
    RecoverSettings recover;
    recover.request.bundle = options->out;
    recover.request.out = (std::filesystem::path(options->out) / "out").string();
    // With --json, recovery's text stays off stdout (its progress too): the
    // one document holds the materials.
    recover.quiet = options->output.quiet || options->output.json;
    const RecoverResult recovered = RunRecover(recover, interrupted);
    if (!options->output.json) return 0;
    doc["recover"] = {{"out", recover.request.out}, {"materials", recovered.materials}};
    PrintJson(doc);
    return 0;
  };
}

CommandRun AddDevicesCommand(CLI::App& app) {
#ifdef LUMIERE_HAVE_LIBCAMERA
  CLI::App* command =
      app.add_subcommand("devices", "List the V4L2 and libcamera cameras with their formats and controls");
#else
  CLI::App* command = app.add_subcommand("devices", "List the V4L2 cameras with their formats and controls");
#endif
  auto output = std::make_shared<OutputFlags>();
  AddOutputFlags(command, output.get(), "Print the cameras as JSON on stdout");
  return [output] {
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
    if (output->json) {
      PrintJson(doc);
      return 0;
    }
    if (output->quiet) return 0;
    for (const auto& d : doc["v4l2"]) {
      std::cout << d["node"].get<std::string>() << ": " << d["card"].get<std::string>() << " ("
                << d["driver"].get<std::string>() << ")\n  formats:";
      for (const auto& f : d["formats"]) std::cout << " " << f.get<std::string>();
      std::cout << "\n  controls:";
      for (const auto& c : d["controls"])
        std::cout << " " << c["name"].get<std::string>() << " [" << c["min"].get<int64_t>() << ", "
                  << c["max"].get<int64_t>() << "]";
      std::cout << "\n";
    }
    if (doc["v4l2"].empty()) std::cout << "no V4L2 capture device found\n";
#ifdef LUMIERE_HAVE_LIBCAMERA
    for (const auto& c : doc["libcamera"]) {
      const std::string model = c["model"].get<std::string>();
      std::cout << c["source"].get<std::string>() << ": " << c["id"].get<std::string>()
                << (model.empty() ? "" : " (" + model + ")") << "\n  formats:";
      for (const auto& f : c["formats"]) std::cout << " " << f.get<std::string>();
      std::cout << "\n  controls:";
      for (const auto& control : c["controls"]) std::cout << " " << control.get<std::string>();
      std::cout << "\n";
    }
    if (doc["libcamera"].empty()) std::cout << "no libcamera camera found\n";
#endif
    return 0;
  };
}

}  // namespace lumiere
