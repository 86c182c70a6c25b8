#include "pipeline/calibrate.h"

#include <cmath>
#include <map>
#include <memory>

#include "calib/register_bundle.h"
#include "calib/tag_detector.h"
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

}  // namespace

namespace {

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

CalibrateResult CalibrateCamera(const CalibrateRequest& request, ProgressSink& sink,
                                const CancelToken& cancel) {
  // Detection over the views is the long part: one progress step per input.
  CancellableProgress line(sink, cancel);
  auto step = [&](size_t done) {
    if (!line.Count("detect", done, request.inputs.size())) throw Cancelled();
  };
  CalibrateResult result;
  const int targets =
      int(!request.chessboard.empty()) + int(!request.aprilgrid.empty()) + int(request.bundles);
  if (targets != 1)
    throw InputError("calibrate", "",
                     "give exactly one target: --chessboard CxR, --aprilgrid CxR, or --bundles");

  CalibrationOptions calibration = request.calibration;
  std::vector<ViewCorners>& views = result.views;
  std::string target;
  if (!request.chessboard.empty()) {
    ChessboardTarget board;
    const auto size = GridSizeOption("--chessboard", request.chessboard, "inner corners");
    board.cols = size[0];
    board.rows = size[1];
    if (request.square <= 0)
      throw InputError("--square", "", "the chessboard needs its square side, a positive length in metres");
    board.square_m = request.square;
    CheckOptions("--chessboard", [&] { board.Check(); });
    target = "chessboard " + request.chessboard;
    calibration.min_corners = board.Corners();
    for (const std::string& file : request.inputs) {
      step(views.size());
      views.push_back(FindChessboardCorners(ReadGreyImage(file, file), board, file));
    }
  } else if (!request.aprilgrid.empty()) {
    AprilgridTarget grid;
    const auto size = GridSizeOption("--aprilgrid", request.aprilgrid, "tags");
    grid.cols = size[0];
    grid.rows = size[1];
    if (request.tag_size <= 0)
      throw InputError("--tag-size", "", "the aprilgrid needs its tag size, a positive length in metres");
    if (request.spacing <= 0)
      throw InputError("--spacing", "", "the aprilgrid needs its tag spacing, a positive ratio (e.g. 0.3)");
    grid.tag_size_m = request.tag_size;
    grid.spacing = request.spacing;
    CheckOptions("--aprilgrid", [&] { grid.Check(); });
    target = "aprilgrid " + request.aprilgrid;
    calibration.min_corners = kMinAprilgridCorners;
    TagDetectorOptions detector_options;
    detector_options.decimate = 1.0;  // small tags far away count
    const TagDetector detector(detector_options);
    for (const std::string& file : request.inputs) {
      step(views.size());
      views.push_back(FindAprilgridCorners(ReadGreyImage(file, file), grid, detector, file));
    }
  } else {
    target = "bundles";
    calibration.min_corners = kMinBundleCorners;
    std::map<std::string, std::unique_ptr<TagDetector>> detectors;  // by family
    for (const std::string& root : request.inputs) {
      step(views.size());
      const Bundle bundle = LoadBundle(root);
      line.Done();
      for (const Warning& w : bundle.warnings) line.Warn(w);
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

  line.Count("detect", views.size(), request.inputs.size());
  line.Done();
  for (const ViewCorners& v : views)
    for (const std::string& note : v.notes) line.Note("note: " + v.name + ": " + note);
  for (const ViewFit& v : ScreenViews(views, calibration))
    if (!v.used) line.Note("dropped view " + v.name + ": " + v.why);
  result.calibration = Calibrate(views, calibration);
  const Calibration& cal = result.calibration;
  result.camera = IntrinsicsJson(cal.camera);
  result.summary = SummaryJson(cal, target, views);
  result.camera["calibration"] = result.summary;  // extra field: readers of camera.json ignore it
  WriteFileAtomic(request.out, ToJsonText(result.camera, 2) + "\n");
  return result;
}

}  // namespace lumiere
