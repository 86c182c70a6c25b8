#include "calib/intrinsics.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "calib/opencv_pose.h"
#include "core/base/error.h"

namespace lumiere {
namespace {

std::string SizeText(int width, int height) {
  std::string s = std::to_string(width);
  s.append("x").append(std::to_string(height));
  return s;
}

cv::Mat AsMat(const GreyImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.pixels.data()));
}

// The half-size of cornerSubPix's search window: OpenCV's calibration sample
// uses 11 (a 23 x 23 window), which must not reach the next corner; so at
// most a little under half the smallest spacing between adjacent corners.
int SubPixHalfWindow(const std::vector<cv::Point2f>& corners, int cols, int rows) {
  double spacing = 1e9;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      const cv::Point2f& p = corners[size_t(r) * cols + c];
      if (c + 1 < cols) spacing = std::min(spacing, double(cv::norm(p - corners[size_t(r) * cols + c + 1])));
      if (r + 1 < rows) spacing = std::min(spacing, double(cv::norm(p - corners[size_t(r + 1) * cols + c])));
    }
  return std::clamp(int(std::floor(spacing / 2)) - 1, 2, 11);
}

bool IsPlanar(const std::vector<Eigen::Vector3d>& points) {
  if (points.size() < 4) return true;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= double(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(scatter);
  const Eigen::Vector3d lambda = solver.eigenvalues();  // ascending
  // Thinner than 1/1000 of its extent: planar for OpenCV's initialisation.
  return lambda[0] <= 1e-6 * lambda[2];
}

}  // namespace

std::optional<std::array<int, 2>> ParseGridSize(const std::string& text) {
  const size_t x = text.find_first_of("xX");
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) return std::nullopt;
  std::array<int, 2> out{};
  const char* begin = text.data();
  const auto a = std::from_chars(begin, begin + x, out[0]);
  const auto b = std::from_chars(begin + x + 1, begin + text.size(), out[1]);
  if (a.ec != std::errc() || a.ptr != begin + x || b.ec != std::errc() || b.ptr != begin + text.size())
    return std::nullopt;
  if (out[0] <= 0 || out[1] <= 0 || out[0] > 1000 || out[1] > 1000) return std::nullopt;
  return out;
}

void ChessboardTarget::Check() const {
  if (cols < 2 || rows < 2) throw std::invalid_argument("a chessboard needs at least 2x2 inner corners");
  if (cols == rows)
    throw std::invalid_argument(
        "a square chessboard pattern (" + SizeText(cols, rows) +
        ") has no defined orientation: use one with different numbers of inner corners");
  if (!(square_m > 0) || !std::isfinite(square_m))
    throw std::invalid_argument("the square size must be a positive length in metres");
}

std::vector<Eigen::Vector3d> ChessboardPoints(const ChessboardTarget& board) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(board.Corners());
  for (int i = 0; i < board.rows; ++i)
    for (int j = 0; j < board.cols; ++j) out.emplace_back(j * board.square_m, i * board.square_m, 0.0);
  return out;
}

void AprilgridTarget::Check() const {
  if (cols < 1 || rows < 1) throw std::invalid_argument("an aprilgrid needs at least 1x1 tags");
  if (size_t(cols) * rows > 587)
    throw std::invalid_argument("tag36h11 has 587 ids: the grid has " + std::to_string(cols * rows) +
                                " tags");
  if (!(tag_size_m > 0) || !std::isfinite(tag_size_m))
    throw std::invalid_argument("the tag size must be a positive length in metres");
  if (!(spacing > 0) || !std::isfinite(spacing) || spacing > 10)
    throw std::invalid_argument(
        "the tag spacing must be a positive ratio of the tag size (Kalibr's tagSpacing, e.g. 0.3)");
}

std::array<Eigen::Vector3d, 4> AprilgridTagCorners(const AprilgridTarget& grid, int id) {
  if (id < 0 || id >= grid.cols * grid.rows)
    throw std::out_of_range("tag " + std::to_string(id) + " is not on a " + SizeText(grid.cols, grid.rows) +
                            " aprilgrid");
  const double pitch = (1 + grid.spacing) * grid.tag_size_m;
  const double s = grid.tag_size_m;
  const double x0 = (id % grid.cols) * pitch;
  const double y0 = (id / grid.cols) * pitch;
  // p[0..3]: bottom-left, bottom-right, top-right, top-left; y up the board.
  return {Eigen::Vector3d(x0, y0, 0), Eigen::Vector3d(x0 + s, y0, 0), Eigen::Vector3d(x0 + s, y0 + s, 0),
          Eigen::Vector3d(x0, y0 + s, 0)};
}

ViewCorners FindChessboardCorners(const GreyImage& image, const ChessboardTarget& board,
                                  const std::string& name) {
  board.Check();
  ViewCorners view;
  view.name = name;
  view.width = image.width;
  view.height = image.height;
  view.expected = board.Corners();
  // Too small for the board's squares at 4 pixels each (either way round);
  // OpenCV's adaptive threshold asserts on a few pixels.
  const int small_side = std::min(image.width, image.height),
            large_side = std::max(image.width, image.height);
  if (small_side < 4 * (std::min(board.cols, board.rows) + 1) ||
      large_side < 4 * (std::max(board.cols, board.rows) + 1)) {
    view.notes.push_back("the image (" + SizeText(image.width, image.height) + ") is too small for a " +
                         SizeText(board.cols, board.rows) + " chessboard (4 pixels a square at least)");
    return view;
  }
  const cv::Mat grey = AsMat(image);
  std::vector<cv::Point2f> corners;
  const bool found = cv::findChessboardCorners(grey, cv::Size(board.cols, board.rows), corners,
                                               cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!found || corners.size() != board.Corners()) {
    view.notes.push_back("no " + SizeText(board.cols, board.rows) + " chessboard found");
    return view;
  }
  const int half = SubPixHalfWindow(corners, board.cols, board.rows);
  cv::cornerSubPix(grey, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-4));
  view.object_points = ChessboardPoints(board);
  for (const cv::Point2f& p : corners) view.image_points.emplace_back(p.x, p.y);
  return view;
}

ViewCorners FindAprilgridCorners(const GreyImage& image, const AprilgridTarget& grid,
                                 const TagDetector& detector, const std::string& name) {
  grid.Check();
  ViewCorners view;
  view.name = name;
  view.width = image.width;
  view.height = image.height;
  view.expected = grid.Corners();
  const std::vector<TagDetection> detections = detector.Detect(image);
  std::map<int, int> seen;
  for (const TagDetection& d : detections) ++seen[d.id];
  for (const TagDetection& d : detections) {
    if (d.id >= grid.cols * grid.rows) {
      view.notes.push_back("tag " + std::to_string(d.id) + " is not on the " +
                           SizeText(grid.cols, grid.rows) + " grid: left out");
      continue;
    }
    if (seen[d.id] > 1) {
      // Detections are sorted by id: say it once.
      if (&d == &*std::find_if(detections.begin(), detections.end(),
                               [&](const TagDetection& e) { return e.id == d.id; }))
        view.notes.push_back("tag " + std::to_string(d.id) + " seen " + std::to_string(seen[d.id]) +
                             " times (a stray tag?): left out");
      continue;
    }
    const std::array<Eigen::Vector3d, 4> board = AprilgridTagCorners(grid, d.id);
    for (int c = 0; c < 4; ++c) {
      view.object_points.push_back(board[c]);
      view.image_points.push_back(d.corners[c]);
    }
  }
  return view;
}

ViewCorners TagCorners(const std::vector<TagDetection>& detections, const TagSet& tags, int width, int height,
                       const std::string& name) {
  ViewCorners view;
  view.name = name;
  view.width = width;
  view.height = height;
  view.expected = 4 * tags.tags.size();
  std::map<int, int> seen;
  for (const TagDetection& d : detections) ++seen[d.id];
  std::set<int> noted;
  for (const TagDetection& d : detections) {
    const Tag* tag = tags.Find(d.id);
    if (!tag) {
      if (noted.insert(d.id).second)
        view.notes.push_back("tag " + std::to_string(d.id) + " is not in tags.json: left out");
      continue;
    }
    if (seen[d.id] > 1) {
      if (noted.insert(d.id).second)
        view.notes.push_back("tag " + std::to_string(d.id) + " seen " + std::to_string(seen[d.id]) +
                             " times: left out");
      continue;
    }
    for (int c = 0; c < 4; ++c) {
      view.object_points.push_back(tag->corners[c]);
      view.image_points.push_back(d.corners[c]);
    }
  }
  return view;
}

void CalibrationOptions::Check() const {
  if (min_views < 1) throw std::invalid_argument("min_views must be at least 1");
  if (min_corners < 4) throw std::invalid_argument("min_corners must be at least 4 (a homography)");
  if (use_guess && !guess) throw std::invalid_argument("use_guess without a guess");
  if (guess && !(guess->fx > 0 && guess->fy > 0))
    throw std::invalid_argument("the initial guess needs positive focal lengths");
}

double ReprojectionRms(const ViewCorners& view, const Camera& camera, const Rigid3d& cam_from_target) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < view.object_points.size(); ++i) {
    const std::optional<Eigen::Vector2d> p = camera.Project(cam_from_target * view.object_points[i]);
    if (!p) return std::numeric_limits<double>::infinity();
    sum += (*p - view.image_points[i]).squaredNorm();
    ++n;
  }
  return n ? std::sqrt(sum / double(n)) : 0.0;
}

std::vector<ViewFit> ScreenViews(const std::vector<ViewCorners>& views, const CalibrationOptions& options) {
  std::vector<ViewFit> out;
  for (const ViewCorners& v : views) {
    if (v.image_points.size() != v.object_points.size())
      throw std::invalid_argument("view " + v.name + ": as many object points as image points expected");
    ViewFit fit;
    fit.name = v.name;
    fit.corners = v.image_points.size();
    fit.expected = v.expected;
    if (fit.corners < options.min_corners) {
      fit.used = false;
      fit.why = "found " + std::to_string(fit.corners) + " of " + std::to_string(fit.expected) +
                " corners, need >= " + std::to_string(options.min_corners);
    }
    out.push_back(fit);
  }
  return out;
}

Calibration Calibrate(const std::vector<ViewCorners>& views, const CalibrationOptions& options) {
  options.Check();
  Calibration out;
  if (views.empty()) throw CalibrationError("no views to calibrate from");
  const ViewCorners& first = views.front();
  for (const ViewCorners& v : views)
    if (v.width != first.width || v.height != first.height)
      throw InputError(v.name, "",
                       "the image is " + SizeText(v.width, v.height) + " but the first view (" + first.name +
                           ") is " + SizeText(first.width, first.height) +
                           ": every view must come from one camera at one size");

  out.views = ScreenViews(views, options);
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<size_t> used;  // index into views
  bool planar = true;
  for (size_t i = 0; i < views.size(); ++i) {
    const ViewCorners& v = views[i];
    if (!out.views[i].used) continue;
    std::vector<cv::Point3f> obj;
    std::vector<cv::Point2f> img;
    for (size_t k = 0; k < v.object_points.size(); ++k) {
      const Eigen::Vector3d& p = v.object_points[k];
      obj.emplace_back(float(p.x()), float(p.y()), float(p.z()));
      img.emplace_back(float(v.image_points[k].x()), float(v.image_points[k].y()));
    }
    planar = planar && IsPlanar(v.object_points);
    object_points.push_back(std::move(obj));
    image_points.push_back(std::move(img));
    used.push_back(i);
  }
  out.used_views = used.size();
  if (used.size() < options.min_views)
    throw CalibrationError("too few usable views (" + std::to_string(used.size()) +
                           "), need >= " + std::to_string(options.min_views));
  if (!planar && !options.use_guess)
    throw CalibrationError("the target is not planar: an initial guess of the intrinsics is needed");

  int flags = 0;
  cv::Matx33d K(1, 0, (first.width - 1) / 2.0, 0, 1, (first.height - 1) / 2.0, 0, 0, 1);
  cv::Mat distortion = cv::Mat::zeros(5, 1, CV_64F);
  if (options.use_guess) {
    const Camera& g = *options.guess;
    K = cv::Matx33d(g.fx, 0, g.cx, 0, g.fy, g.cy, 0, 0, 1);
    for (int k = 0; k < 5; ++k) distortion.at<double>(k) = g.distortion[k];
    flags |= cv::CALIB_USE_INTRINSIC_GUESS;
  } else if (options.guess && options.fix_aspect_ratio) {
    K(0, 0) = options.guess->fx;
    K(1, 1) = options.guess->fy;
  }
  if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (options.fix_k3) flags |= cv::CALIB_FIX_K3;

  cv::Mat camera_matrix(K);
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intrinsics, std_extrinsics, per_view;
  try {
    out.rms_px =
        cv::calibrateCamera(object_points, image_points, cv::Size(first.width, first.height), camera_matrix,
                            distortion, rvecs, tvecs, std_intrinsics, std_extrinsics, per_view, flags,
                            cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-12));
  } catch (const cv::Exception& e) {
    throw CalibrationError(std::string("OpenCV's calibrateCamera failed: ") + e.what());
  }
  Camera& c = out.camera;
  c.width = first.width;
  c.height = first.height;
  c.fx = camera_matrix.at<double>(0, 0);
  c.fy = camera_matrix.at<double>(1, 1);
  c.cx = camera_matrix.at<double>(0, 2);
  c.cy = camera_matrix.at<double>(1, 2);
  for (int k = 0; k < 5; ++k) c.distortion[k] = distortion.at<double>(k);
  // OpenCV orders the intrinsics' deviations fx, fy, cx, cy, k1, k2, p1, p2, k3, ...
  for (int k = 0; k < 9 && k < std_intrinsics.rows; ++k) out.stddev[k] = std_intrinsics.at<double>(k);
  if (options.fix_aspect_ratio) out.stddev[0] = out.stddev[1] * c.fx / c.fy;  // fx follows fy
  if (!(c.fx > 0 && c.fy > 0) || !std::isfinite(out.rms_px))
    throw CalibrationError("the calibration diverged (fx " + std::to_string(c.fx) + ", fy " +
                           std::to_string(c.fy) + ")");

  for (size_t u = 0; u < used.size(); ++u) {
    ViewFit& fit = out.views[used[u]];
    fit.cam_from_target = FromRvecTvec(rvecs[u], tvecs[u]);
    fit.rms_px = ReprojectionRms(views[used[u]], c, fit.cam_from_target);
    out.used_corners += fit.corners;
  }
  return out;
}

}  // namespace lumiere
