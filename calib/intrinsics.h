// Intrinsics calibration from several views of a known target (the calibration goal, docs/method.md):
// corners of a chessboard, of a Kalibr aprilgrid, or of the tags of a bundle
// (tags.json), then OpenCV's calibrateCamera (Zhang's method and
// Levenberg-Marquardt over the pinhole + Brown-Conrady model k1, k2, p1, p2,
// k3 of core/geometry/camera.h; OpenCV calib3d, "Camera Calibration").
//
// A view is what one photo shows: its corners with their target-frame
// positions. Views with too few corners are dropped, saying which and why;
// the per-view RMS (pixels) says how well the model explains each one.
//
// The aprilgrid is Kalibr's (ethz-asl/kalibr, aslam_cv/aslam_cameras_april,
// GridCalibrationTargetAprilgrid.cpp): tag 0 at the origin, ids row-major
// along +x then +y, board frame x right and y up as seen facing the printed
// board, z = 0 on the board. Tag (col, row) = (id % cols, id / cols) has its
// black square's corner p[0] at ((1 + spacing) * size * (col, row)); its four
// detection corners p[0..3] (bottom-left, bottom-right, top-right, top-left)
// are offset by (0, 0), (size, 0), (size, size), (0, size).
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/grey_image.h"
#include "calib/tag_detector.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/bundle.h"

namespace lumiere {

// A calibration that cannot be done from what the photos show (exit 1).
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "9x6" -> {9, 6}; nullopt unless two positive integers joined by 'x'.
std::optional<std::array<int, 2>> ParseGridSize(const std::string& text);

// A chessboard of cols x rows inner corners (OpenCV's pattern size, e.g. 9x6
// for a board of 10 x 7 squares), squares of side square_m metres.
struct ChessboardTarget {
  int cols = 0;
  int rows = 0;
  double square_m = 0;
  void Check() const;  // throws std::invalid_argument naming the field
  size_t Corners() const { return size_t(cols) * rows; }
};

// The inner corners in OpenCV's order (row by row, x along a row): corner
// (i, j) at (j * square, i * square, 0).
std::vector<Eigen::Vector3d> ChessboardPoints(const ChessboardTarget& board);

// Kalibr's aprilgrid of cols x rows tag36h11 tags (ids 0 .. cols*rows - 1),
// black squares of side tag_size_m metres, gaps of spacing * tag_size_m.
struct AprilgridTarget {
  int cols = 0;
  int rows = 0;
  double tag_size_m = 0;
  double spacing = 0;  // gap between tags / tag size (Kalibr's tagSpacing)
  void Check() const;
  size_t Corners() const { return 4 * size_t(cols) * rows; }
};

// Tag `id`'s four corners in the board frame, in the detector's order p[0..3]
// (see the top of this file). Throws std::out_of_range for an id off the grid.
std::array<Eigen::Vector3d, 4> AprilgridTagCorners(const AprilgridTarget& grid, int id);

// One photo's correspondences.
struct ViewCorners {
  std::string name;  // the file (or bundle frame) as the user knows it
  int width = 0;     // image size, pixels
  int height = 0;
  std::vector<Eigen::Vector3d> object_points;  // target (or world) frame, metres
  std::vector<Eigen::Vector2d> image_points;   // pixels, OpenCV convention
  size_t expected = 0;                         // corners the target has
  std::vector<std::string> notes;              // detections left out, and why
};

// cv::findChessboardCorners (adaptive threshold, normalised image), then
// cv::cornerSubPix with a window scaled to the corner spacing. A board not
// found gives no corners.
ViewCorners FindChessboardCorners(const GreyImage& image, const ChessboardTarget& board,
                                  const std::string& name);

// tag36h11 detections matched to the grid by id; ids off the grid and ids
// seen twice (a stray tag) are left out with a note.
ViewCorners FindAprilgridCorners(const GreyImage& image, const AprilgridTarget& grid,
                                 const TagDetector& detector, const std::string& name);

// A bundle's frame: detections matched to tags.json by id, object points the
// tags' declared world corners (not planar in general).
ViewCorners TagCorners(const std::vector<TagDetection>& detections, const TagSet& tags, int width, int height,
                       const std::string& name);

struct CalibrationOptions {
  size_t min_views = 3;    // usable views needed (Zhang: 3 for all of K with a planar target)
  size_t min_corners = 4;  // per view; fewer and the view is dropped
  bool fix_aspect_ratio =
      false;            // fx / fy fixed at the initial guess's ratio (OpenCV's CALIB_FIX_ASPECT_RATIO)
  bool fix_k3 = false;  // k3 = 0 (for weakly constraining views)
  // The starting intrinsics. Required for non-planar targets (bundles),
  // where OpenCV cannot initialise K itself; ignored otherwise unless
  // use_guess.
  std::optional<Camera> guess;
  bool use_guess = false;
  void Check() const;
};

struct ViewFit {
  std::string name;
  bool used = true;
  std::string why;     // when not used
  size_t corners = 0;  // found
  size_t expected = 0;
  double rms_px = 0;  // of its corners under the final model, when used
  Rigid3d cam_from_target;
};

struct Calibration {
  Camera camera;
  double rms_px = 0;           // over every corner of the used views
  std::vector<ViewFit> views;  // every view, used or not, in input order
  size_t used_views = 0;
  size_t used_corners = 0;
  // Standard deviations of fx, fy, cx, cy, k1, k2, p1, p2, k3 (OpenCV's
  // estimate from the Jacobian and the residuals; 0 for fixed ones).
  std::array<double, 9> stddev{};
};

// Which views have enough corners: one ViewFit per view, `used` false with
// "found N of M corners, need >= K" for the others (Calibrate's first step,
// for saying so before it fails).
std::vector<ViewFit> ScreenViews(const std::vector<ViewCorners>& views, const CalibrationOptions& options);

// Calibrates from the views. Views with fewer than min_corners corners are
// dropped ("found N of M corners, need >= K"); fewer than min_views usable
// views is a CalibrationError; a view whose image size differs from the
// first view's is an InputError naming it.
Calibration Calibrate(const std::vector<ViewCorners>& views, const CalibrationOptions& options);

// RMS in pixels of the distance between image points and the projections of
// the object points by `camera` at `cam_from_target`.
double ReprojectionRms(const ViewCorners& view, const Camera& camera, const Rigid3d& cam_from_target);

}  // namespace lumiere
