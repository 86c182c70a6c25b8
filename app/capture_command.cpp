// `lumiere capture --source v4l2:/dev/videoN | libcamera:N | replay:DIR
// --out BUNDLE [--then recover]`.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "app/commands.h"
#include "app/recover.h"
#include "capture/capture_session.h"
#include "capture/devices.h"
#include "cli/output.h"
#include "cli/signals.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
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
      if (used != item.size() || !std::isfinite(stops.back())) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw CaptureError("--bracket: '" + item + "' is not a number of stops (e.g. --bracket -2,-1,0,1,2)",
                         CaptureFailure::kRequest);
    }
  }
  return stops;
}

}  // namespace

CommandRun AddCaptureCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  struct Options {
    std::string source, out, bracket, scene, then;
    bool force = false;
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
  command->add_flag("--force", options->force, "Replace --out even when it is not an earlier lumiere output");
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
          CaptureFailure::kRequest);
    const bool replay = options->source.rfind("replay:", 0) == 0;
    options->capture.frames = options->frames >= 0 ? options->frames : replay ? 0 : 1;
    const std::vector<std::filesystem::path> inputs = {replay ? options->source.substr(7) : "",
                                                       options->scene};
    options->out = CheckOutputFolder("--out", options->out, inputs, options->force, "bundle").string();
    std::unique_ptr<FrameSource> source = OpenFrameSource(options->source, options->width, options->realtime);
    // RunCapture asks `interrupted` once before each frame: the progress line counts them.
    ProgressLine line(options->output.quiet, interrupted, options->output.json);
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
    // From here the bundle is whole: a stop before recover's own says so.
    const std::string left = "the captured bundle " + options->out + " is whole; recover wrote nothing";
    if (!options->then.empty()) SetWatchdogNote(left);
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
    // With --json, recovery's text stays off stdout (its progress too).
    recover.quiet = options->output.quiet || options->output.json;
    const RecoverResult recovered = RunRecover(recover, interrupted, left);
    SetWatchdogNote("the captured bundle " + options->out + " and its recovery are whole");
    if (!options->output.json) return 0;
    doc["recover"] = {{"out", recover.request.out}, {"materials", recovered.materials}};
    PrintJson(doc);
    return 0;
  };
}

}  // namespace lumiere
