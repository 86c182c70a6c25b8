// `lumiere calibrate (--chessboard CxR --square S | --aprilgrid CxR --tag-size S
// --spacing F | --bundles) INPUT... --out camera.json [--json]`: the camera's
// intrinsics (OpenCV's model, k1 k2 p1 p2 k3) from several views of a known
// target, written as camera.json (docs/bundle_format.md) atomically, with the
// RMS per view. See docs/calibration.md.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/commands.h"
#include "calib/intrinsics.h"
#include "calib/register_bundle.h"
#include "calib/tag_detector.h"
#include "cli/output.h"
#include "core/base/error.h"
#include "core/base/json_field.h"
#include "core/base/text_file.h"
#include "core/io/bundle.h"

namespace lumiere {
namespace {

// Views a target needs to count: a chessboard is found whole or not at all;
// an aprilgrid view needs 4 tags (Kalibr's minTagsForValidObs); a room view
// 2 tags, so that its pose does not rest on one tag's IPPE ambiguity.
constexpr size_t kMinAprilgridCorners = 16;
constexpr size_t kMinBundleCorners = 8;
// The focal guess for bundles without camera.json: a 60 degree horizontal
// field of view, as `lumiere register` assumes.
constexpr double kGuessHfovDeg = 60.0;

std::array<int, 2> GridSizeOption(const std::string& option, const std::string& value,
                                  const std::string& what) {
  const auto size = ParseGridSize(value);
  if (!size) throw InputError(option, "", "expected COLSxROWS " + what + " (e.g. 9x6), got '" + value + "'");
  return *size;
}

void CheckTarget(const std::string& option, const std::function<void()>& check) {
  try {
    check();
  } catch (const std::invalid_argument& e) {
    throw InputError(option, "", e.what());
  }
}

nlohmann::json CameraJson(const Camera& c) {
  return {{"width", c.width}, {"height", c.height},        {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx},
          {"cy", c.cy},       {"distortion", c.distortion}};
}

nlohmann::json SummaryJson(const Calibration& cal, const std::string& target,
                           const std::vector<ViewCorners>& views) {
  nlohmann::json view_list = nlohmann::json::array();
  for (size_t i = 0; i < cal.views.size(); ++i) {
    const ViewFit& v = cal.views[i];
    nlohmann::json j = {{"file", v.name}, {"used", v.used}, {"corners", v.corners}, {"expected", v.expected}};
    if (v.used)
      j["rms_px"] = v.rms_px;
    else
      j["why"] = v.why;
    if (!views[i].notes.empty()) j["notes"] = views[i].notes;
    view_list.push_back(j);
  }
  static const char* names[9] = {"fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2", "k3"};
  nlohmann::json stddev;
  for (int k = 0; k < 9; ++k) stddev[names[k]] = cal.stddev[k];
  return {{"target", target},
          {"rms_px", cal.rms_px},
          {"used_views", cal.used_views},
          {"used_corners", cal.used_corners},
          {"stddev", stddev},
          {"views", view_list}};
}

}  // namespace

CommandRun AddCalibrateCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  struct Options {
    std::vector<std::string> inputs;
    std::string out;
    OutputFlags output;
    std::string chessboard, aprilgrid;
    bool bundles = false;
    double square = 0, tag_size = 0, spacing = 0;
    bool fix_aspect_ratio = false;
    bool fix_k3 = false;
    size_t min_views = 3;
  };
  auto options = std::make_shared<Options>();
  CLI::App* command =
      app.add_subcommand("calibrate", "Intrinsics (OpenCV's model) from several views of a known target");
  command->add_option("INPUT", options->inputs, "Images of the target, or bundle folders with --bundles")
      ->required();
  command->add_option("--out", options->out, "camera.json to write")->required();
  command->add_option("--chessboard", options->chessboard,
                      "A chessboard of COLSxROWS inner corners, e.g. 9x6");
  command->add_option("--square", options->square, "The chessboard's square side, metres");
  command->add_option("--aprilgrid", options->aprilgrid,
                      "A Kalibr-layout grid of COLSxROWS tag36h11 tags (ids 0.. from the bottom-left)");
  command->add_option("--tag-size", options->tag_size,
                      "The aprilgrid's tag size (black square's edge), metres");
  command->add_option("--spacing", options->spacing,
                      "The aprilgrid's gap between tags / tag size (Kalibr's tagSpacing)");
  command->add_flag(
      "--bundles", options->bundles,
      "INPUTs are bundles: their tags (tags.json) are the target, camera.json the initial guess");
  command->add_flag("--fix-aspect-ratio", options->fix_aspect_ratio, "Estimate one focal length (fx = fy)");
  command->add_flag("--fix-k3", options->fix_k3, "Keep k3 = 0");
  command->add_option("--min-views", options->min_views, "Usable views needed")
      ->check(CLI::Range(size_t(1), size_t(1000)))
      ->capture_default_str();
  AddOutputFlags(command, &options->output, "Print a summary as JSON on stdout");

  return [options, interrupted] {
    // Detection over the views is the long part: one progress step per input.
    ProgressLine line(options->output.quiet, interrupted);
    auto step = [&](size_t done) {
      if (!line.Count("detect", done, options->inputs.size())) throw Cancelled();
    };
    const int targets =
        int(!options->chessboard.empty()) + int(!options->aprilgrid.empty()) + int(options->bundles);
    if (targets != 1)
      throw InputError("calibrate", "",
                       "give exactly one target: --chessboard CxR, --aprilgrid CxR, or --bundles");

    CalibrationOptions calibration;
    calibration.min_views = options->min_views;
    calibration.fix_aspect_ratio = options->fix_aspect_ratio;
    calibration.fix_k3 = options->fix_k3;
    std::vector<ViewCorners> views;
    std::string target;
    if (!options->chessboard.empty()) {
      ChessboardTarget board;
      const auto size = GridSizeOption("--chessboard", options->chessboard, "inner corners");
      board.cols = size[0];
      board.rows = size[1];
      if (options->square <= 0)
        throw InputError("--square", "", "the chessboard needs its square side, a positive length in metres");
      board.square_m = options->square;
      CheckTarget("--chessboard", [&] { board.Check(); });
      target = "chessboard " + options->chessboard;
      calibration.min_corners = board.Corners();
      for (const std::string& file : options->inputs) {
        step(views.size());
        views.push_back(FindChessboardCorners(ReadGreyImage(file, file), board, file));
      }
    } else if (!options->aprilgrid.empty()) {
      AprilgridTarget grid;
      const auto size = GridSizeOption("--aprilgrid", options->aprilgrid, "tags");
      grid.cols = size[0];
      grid.rows = size[1];
      if (options->tag_size <= 0)
        throw InputError("--tag-size", "", "the aprilgrid needs its tag size, a positive length in metres");
      if (options->spacing <= 0)
        throw InputError("--spacing", "", "the aprilgrid needs its tag spacing, a positive ratio (e.g. 0.3)");
      grid.tag_size_m = options->tag_size;
      grid.spacing = options->spacing;
      CheckTarget("--aprilgrid", [&] { grid.Check(); });
      target = "aprilgrid " + options->aprilgrid;
      calibration.min_corners = kMinAprilgridCorners;
      TagDetectorOptions detector_options;
      detector_options.decimate = 1.0;  // small tags far away count
      const TagDetector detector(detector_options);
      for (const std::string& file : options->inputs) {
        step(views.size());
        views.push_back(FindAprilgridCorners(ReadGreyImage(file, file), grid, detector, file));
      }
    } else {
      target = "bundles";
      calibration.min_corners = kMinBundleCorners;
      std::map<std::string, std::unique_ptr<TagDetector>> detectors;  // by family
      for (const std::string& root : options->inputs) {
        step(views.size());
        const Bundle bundle = LoadBundle(root);
        line.Done();
        PrintWarnings(options->output, bundle.warnings);
        std::string tags_file = root;
        tags_file.append("/tags.json");
        if (!bundle.tags || bundle.tags->tags.empty())
          throw InputError(tags_file, "", "--bundles calibrates from the tags: this bundle has none");
        if (bundle.frames.empty()) throw InputError(root, "", "the bundle has no frames to calibrate from");
        const size_t frame = DetectionFrame(bundle);
        const GreyImage grey = FrameForDetection(bundle, frame);
        auto& detector = detectors[bundle.tags->family];
        if (!detector) {
          TagDetectorOptions detector_options;
          detector_options.family = bundle.tags->family;
          detector_options.decimate = 1.0;
          detector = std::make_unique<TagDetector>(detector_options);
        }
        std::string name = root;
        name.append("/").append(bundle.frames[frame].file);
        views.push_back(TagCorners(detector->Detect(grey), *bundle.tags, grey.width, grey.height, name));
        if (!calibration.guess && bundle.camera) calibration.guess = bundle.camera->camera;
      }
      if (!calibration.guess) {
        Camera guess;
        guess.width = views.front().width;
        guess.height = views.front().height;
        guess.fx = guess.fy = (guess.width / 2.0) / std::tan(kGuessHfovDeg * M_PI / 360);
        guess.cx = (guess.width - 1) / 2.0;
        guess.cy = (guess.height - 1) / 2.0;
        calibration.guess = guess;
      }
      calibration.use_guess = true;
    }

    line.Count("detect", views.size(), options->inputs.size());
    line.Done();
    for (const ViewCorners& v : views)
      for (const std::string& note : v.notes) PrintWarning(options->output, v.name + ": " + note, "note");
    for (const ViewFit& v : ScreenViews(views, calibration))
      if (!v.used) PrintWarning(options->output, "dropped view " + v.name + ": " + v.why, "");
    const Calibration cal = Calibrate(views, calibration);

    nlohmann::json camera = CameraJson(cal.camera);
    const nlohmann::json summary = SummaryJson(cal, target, views);
    camera["calibration"] = summary;  // extra field: readers of camera.json ignore it
    WriteFileAtomic(options->out, ToJsonText(camera, 2) + "\n");

    if (options->output.json) {
      nlohmann::json out = summary;
      out["camera"] = CameraJson(cal.camera);
      out["out"] = options->out;
      out["written"] = {options->out};
      PrintJson(out);
      return 0;
    }
    if (options->output.quiet) return 0;
    std::cout << std::fixed << std::setprecision(3);
    for (const ViewFit& v : cal.views) {
      if (v.used)
        std::cout << "view " << v.name << ": " << v.corners << " corners, RMS " << v.rms_px << " px\n";
      else
        std::cout << "view " << v.name << ": dropped (" << v.why << ")\n";
    }
    const Camera& c = cal.camera;
    std::cout << "calibrated from " << cal.used_views << " of " << cal.views.size() << " views ("
              << cal.used_corners << " corners): RMS " << cal.rms_px << " px\n"
              << std::setprecision(2) << "  fx " << c.fx << " (+- " << cal.stddev[0] << ")  fy " << c.fy
              << " (+- " << cal.stddev[1] << ")  cx " << c.cx << " (+- " << cal.stddev[2] << ")  cy " << c.cy
              << " (+- " << cal.stddev[3] << ") px\n"
              << std::setprecision(5) << "  k1 " << c.distortion[0] << "  k2 " << c.distortion[1] << "  p1 "
              << c.distortion[2] << "  p2 " << c.distortion[3] << "  k3 " << c.distortion[4] << "\n"
              << "wrote " << options->out << "\n";
    return 0;
  };
}

}  // namespace lumiere
