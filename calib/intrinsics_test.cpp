// Intrinsics calibration against known cameras: exact projections of the
// target by cv::projectPoints (the maths alone), then pictures of a
// chessboard and of an aprilgrid rendered through a known camera with lens
// distortion (corner finding, the aprilgrid's layout and corner order, and
// the maths together).
#include "calib/intrinsics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "core/base/error.h"

namespace lumiere {
namespace {

Camera TrueCamera() {
  Camera c;
  c.width = 640, c.height = 480;
  c.fx = 610, c.fy = 604, c.cx = 325.5, c.cy = 236.25;
  c.distortion = {-0.21, 0.06, 0.0012, -0.0007, 0.0};
  return c;
}

// The board in front of the camera, tilted by up to ~35 degrees about both
// axes and shifted so that its corners reach the image's edges, where the
// distortion shows. `centre` is the target-frame point the camera looks at.
// With `facing_z`, the camera sees the board's +z side, its +y up in the
// picture (an aprilgrid's printed side); otherwise the -z side with +y down
// (OpenCV's chessboard convention; the chessboard looks the same either way).
std::vector<Rigid3d> Poses(const Eigen::Vector3d& centre, double distance, int count, bool facing_z = false) {
  std::vector<Rigid3d> out;
  for (int i = 0; i < count; ++i) {
    const double a = 2 * M_PI * i / count;
    const double tilt_x = 0.55 * std::sin(a), tilt_y = 0.55 * std::cos(a + 0.4),
                 roll = 0.25 * std::sin(2 * a);
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(tilt_x, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(tilt_y, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix() *
                              (facing_z ? Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix()
                                        : Eigen::Matrix3d::Identity());
    Rigid3d cam_from_target;
    cam_from_target.R = R;
    const Eigen::Vector3d offset(0.035 * distance * std::cos(3 * a), 0.03 * distance * std::sin(3 * a),
                                 distance);
    cam_from_target.t = offset - R * centre;
    out.push_back(cam_from_target);
  }
  return out;
}

std::vector<Eigen::Vector2d> ProjectWithOpenCv(const std::vector<Eigen::Vector3d>& points, const Camera& c,
                                               const Rigid3d& cam_from_target) {
  std::vector<cv::Point3d> obj;
  for (const auto& p : points) obj.emplace_back(p.x(), p.y(), p.z());
  cv::Matx33d R;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) R(r, k) = cam_from_target.R(r, k);
  cv::Vec3d rvec;
  cv::Rodrigues(R, rvec);
  const cv::Vec3d tvec(cam_from_target.t.x(), cam_from_target.t.y(), cam_from_target.t.z());
  const cv::Matx33d K(c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, rvec, tvec, K, std::vector<double>(c.distortion.begin(), c.distortion.end()), img);
  std::vector<Eigen::Vector2d> out;
  for (const auto& p : img) out.emplace_back(p.x, p.y);
  return out;
}

// "view3": built with append (GCC 12 warns falsely on "a" + std::string + "b").
std::string Name(const char* prefix, size_t i, const char* suffix = "") {
  std::string s = prefix;
  s.append(std::to_string(i)).append(suffix);
  return s;
}

ViewCorners SyntheticView(const std::vector<Eigen::Vector3d>& points, const Camera& c, const Rigid3d& pose,
                          const std::string& name, double noise_px = 0, unsigned seed = 1) {
  ViewCorners v;
  v.name = name;
  v.width = c.width;
  v.height = c.height;
  v.expected = points.size();
  v.object_points = points;
  v.image_points = ProjectWithOpenCv(points, c, pose);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_px);
  if (noise_px > 0)
    for (auto& p : v.image_points) p += Eigen::Vector2d(noise(rng), noise(rng));
  return v;
}

TEST(ParseGridSize, AcceptsColsByRowsOnly) {
  EXPECT_EQ(ParseGridSize("9x6"), (std::array<int, 2>{9, 6}));
  EXPECT_EQ(ParseGridSize("12X8"), (std::array<int, 2>{12, 8}));
  for (const char* bad : {"9by6", "9x", "x6", "9", "0x6", "-1x6", "9x6x", "9x6 ", " 9x6", "9.5x6", ""})
    EXPECT_FALSE(ParseGridSize(bad)) << bad;
}

TEST(Chessboard, PointsRowByRow) {
  const ChessboardTarget board{9, 6, 0.025};
  const auto p = ChessboardPoints(board);
  ASSERT_EQ(p.size(), 54u);
  EXPECT_EQ(p[0], Eigen::Vector3d(0, 0, 0));
  EXPECT_NEAR(p[1].x(), 0.025, 1e-15);
  EXPECT_NEAR(p[9].y(), 0.025, 1e-15);  // first corner of the second row
  EXPECT_NEAR(p[53].x(), 8 * 0.025, 1e-15);
  EXPECT_NEAR(p[53].y(), 5 * 0.025, 1e-15);
  EXPECT_THROW((ChessboardTarget{6, 6, 0.025}.Check()), std::invalid_argument);  // no orientation
  EXPECT_THROW((ChessboardTarget{9, 6, 0}.Check()), std::invalid_argument);
}

TEST(Aprilgrid, KalibrLayout) {
  // Kalibr's GridCalibrationTargetAprilgrid::createGridPoints: corner column c
  // at (c / 2) (1 + spacing) size + (c % 2) size, the same for rows (y up),
  // with a tag's p[0..3] at grid points (0,0), (1,0), (1,1), (0,1).
  const AprilgridTarget grid{6, 6, 0.088, 0.3};
  const double pitch = 1.3 * 0.088;
  const auto t0 = AprilgridTagCorners(grid, 0);
  EXPECT_EQ(t0[0], Eigen::Vector3d(0, 0, 0));
  EXPECT_NEAR(t0[1].x(), 0.088, 1e-15);
  EXPECT_NEAR(t0[2].x(), 0.088, 1e-15);
  EXPECT_NEAR(t0[2].y(), 0.088, 1e-15);
  EXPECT_NEAR(t0[3].y(), 0.088, 1e-15);
  EXPECT_NEAR(t0[3].x(), 0, 1e-15);
  const auto t1 = AprilgridTagCorners(grid, 1);  // next along +x
  EXPECT_NEAR(t1[0].x(), pitch, 1e-15);
  EXPECT_NEAR(t1[0].y(), 0, 1e-15);
  const auto t6 = AprilgridTagCorners(grid, 6);  // first of the second row, along +y
  EXPECT_NEAR(t6[0].x(), 0, 1e-15);
  EXPECT_NEAR(t6[0].y(), pitch, 1e-15);
  const auto t35 = AprilgridTagCorners(grid, 35);
  EXPECT_NEAR(t35[2].x(), 5 * pitch + 0.088, 1e-15);
  EXPECT_NEAR(t35[2].y(), 5 * pitch + 0.088, 1e-15);
  // Counter-clockwise seen from +z: the printed side faces +z (tags.json's rule).
  EXPECT_GT((t0[1] - t0[0]).cross(t0[3] - t0[0]).z(), 0);
  EXPECT_THROW(AprilgridTagCorners(grid, 36), std::out_of_range);
  EXPECT_THROW(AprilgridTagCorners(grid, -1), std::out_of_range);
}

TEST(Calibrate, RecoversKnownCameraFromExactProjections) {
  const Camera truth = TrueCamera();
  const ChessboardTarget board{9, 6, 0.025};
  const auto points = ChessboardPoints(board);
  std::vector<ViewCorners> views;
  const auto poses = Poses({0.1, 0.0625, 0}, 0.4, 12);
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back(SyntheticView(points, truth, poses[i], Name("view", size_t(i))));
  CalibrationOptions options;
  options.min_corners = board.Corners();
  const Calibration cal = Calibrate(views, options);
  // Exact data: the only error left is the float storage of the points
  // (1e-7 relative) and the solver's tolerance.
  EXPECT_LT(cal.rms_px, 1e-3);
  EXPECT_NEAR(cal.camera.fx, truth.fx, 1e-3 * truth.fx);
  EXPECT_NEAR(cal.camera.fy, truth.fy, 1e-3 * truth.fy);
  EXPECT_NEAR(cal.camera.cx, truth.cx, 0.05);
  EXPECT_NEAR(cal.camera.cy, truth.cy, 0.05);
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(cal.camera.distortion[k], truth.distortion[k], 2e-3) << "coefficient " << k;
  EXPECT_EQ(cal.used_views, 12u);
  EXPECT_EQ(cal.used_corners, 12u * 54);
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_TRUE(cal.views[i].used);
    EXPECT_LT(cal.views[i].rms_px, 1e-3);  // core's Camera::Project agrees with cv::projectPoints
    EXPECT_LT((cal.views[i].cam_from_target.t - poses[i].t).norm(), 1e-4);
  }
}

TEST(Calibrate, NoiseOfATenthOfAPixel) {
  const Camera truth = TrueCamera();
  const auto points = ChessboardPoints({9, 6, 0.025});
  std::vector<ViewCorners> views;
  const auto poses = Poses({0.1, 0.0625, 0}, 0.4, 12);
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back(SyntheticView(points, truth, poses[i], Name("view", size_t(i)), 0.1, unsigned(i + 1)));
  CalibrationOptions options;
  options.min_corners = 54;
  const Calibration cal = Calibrate(views, options);
  // The RMS distance estimates the noise: 0.1 px per coordinate is 0.14 px in
  // distance (less the parameters' share, 1%).
  EXPECT_NEAR(cal.rms_px, 0.1 * std::sqrt(2.0), 0.015);
  // Tolerances: 0.3% and 1 px, well above the standard deviations OpenCV
  // reports for this set-up (~0.1% and ~0.3 px) and well below the calibration goal's 1% / 3 px.
  EXPECT_NEAR(cal.camera.fx, truth.fx, 3e-3 * truth.fx);
  EXPECT_NEAR(cal.camera.fy, truth.fy, 3e-3 * truth.fy);
  EXPECT_NEAR(cal.camera.cx, truth.cx, 1.0);
  EXPECT_NEAR(cal.camera.cy, truth.cy, 1.0);
  EXPECT_GT(cal.stddev[0], 0);
  EXPECT_LT(cal.stddev[0], 3e-3 * truth.fx);
}

TEST(Calibrate, DropsViewsWithTooFewCornersAndSaysWhy) {
  const Camera truth = TrueCamera();
  const auto points = ChessboardPoints({9, 6, 0.025});
  const auto poses = Poses({0.1, 0.0625, 0}, 0.4, 6);
  std::vector<ViewCorners> views;
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back(SyntheticView(points, truth, poses[i], Name("v", size_t(i))));
  views[2].object_points.resize(10);
  views[2].image_points.resize(10);
  CalibrationOptions options;
  options.min_corners = 54;
  const Calibration cal = Calibrate(views, options);
  EXPECT_FALSE(cal.views[2].used);
  EXPECT_EQ(cal.views[2].why, "found 10 of 54 corners, need >= 54");
  EXPECT_EQ(cal.used_views, 5u);
  EXPECT_NEAR(cal.camera.fx, truth.fx, 1e-3 * truth.fx);

  views.resize(3);  // v0, v1 and the short v2: two usable
  try {
    Calibrate(views, options);
    FAIL() << "expected a CalibrationError";
  } catch (const CalibrationError& e) {
    EXPECT_STREQ(e.what(), "too few usable views (2), need >= 3");
  }
}

TEST(Calibrate, ViewsOfAnotherSizeAreAnInputErrorNamingTheFile) {
  const Camera truth = TrueCamera();
  const auto points = ChessboardPoints({9, 6, 0.025});
  const auto poses = Poses({0.1, 0.0625, 0}, 0.4, 4);
  std::vector<ViewCorners> views;
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back(SyntheticView(points, truth, poses[i], Name("v", i, ".png")));
  views[3].width = 800;
  try {
    Calibrate(views, CalibrationOptions{});
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "v3.png");
    EXPECT_NE(std::string(e.what()).find("800x480"), std::string::npos) << e.what();
  }
}

TEST(Calibrate, NonPlanarTagsNeedAndUseAGuess) {
  // Tags on three walls of a room corner, as in a bundle's tags.json: their
  // corners are not coplanar, which OpenCV calibrates only from a guess.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) {
      const double u = 0.3 + 0.35 * i, v = 0.4 + 0.4 * j;
      points.emplace_back(u, 2.5, v);                          // back wall
      points.emplace_back(0.0, 2.5 - u, v);                    // left wall
      points.emplace_back(0.2 + 0.3 * i, 2.3 - 0.3 * j, 0.0);  // floor
    }
  const Camera truth = TrueCamera();
  std::vector<ViewCorners> views;
  for (int k = 0; k < 5; ++k) {
    // From inside the room, looking at the corner (0, 2.5, 0.6).
    const Eigen::Vector3d centre(1.6 + 0.15 * k, 0.2 + 0.1 * (k % 3), 1.4 + 0.05 * k);
    const Rigid3d pose = CamFromWorldLookingAt(centre, {0.5, 2.0, 0.6});
    views.push_back(SyntheticView(points, truth, pose, Name("bundle", size_t(k)), 0.05, unsigned(k + 7)));
  }
  CalibrationOptions options;
  options.fix_k3 = true;
  EXPECT_THROW(Calibrate(views, options), CalibrationError);
  Camera guess = truth;
  guess.fx = guess.fy = 560;  // 8% off
  guess.cx = 319.5, guess.cy = 239.5;
  guess.distortion = {0, 0, 0, 0, 0};
  options.guess = guess;
  options.use_guess = true;
  const Calibration cal = Calibrate(views, options);
  EXPECT_LT(cal.rms_px, 0.1);
  EXPECT_NEAR(cal.camera.fx, truth.fx, 5e-3 * truth.fx);
  EXPECT_NEAR(cal.camera.fy, truth.fy, 5e-3 * truth.fy);
  EXPECT_NEAR(cal.camera.cx, truth.cx, 2.0);
  EXPECT_NEAR(cal.camera.cy, truth.cy, 2.0);
}

// --- Rendered pictures -------------------------------------------------------

// A board drawn on a bitmap, with the map from board metres (X, Y) to bitmap
// pixel coordinates (pixel centres at integers).
struct BoardBitmap {
  cv::Mat pixels;  // CV_8UC1
  cv::Matx33d bitmap_from_board;
};

// `value(X, Y)` gives the board's grey level at a board point; the bitmap
// covers [x0, x1] x [y0, y1] at `ppm` pixels per metre, its first row at y1
// when `y_up` (an aprilgrid), at y0 otherwise (a chessboard).
template <typename F>
BoardBitmap DrawBoard(double x0, double x1, double y0, double y1, double ppm, bool y_up, F value) {
  BoardBitmap b;
  const int w = int(std::ceil((x1 - x0) * ppm)), h = int(std::ceil((y1 - y0) * ppm));
  b.pixels = cv::Mat(h, w, CV_8UC1);
  // Supersampled 4 x 4 within each bitmap pixel.
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      int sum = 0;
      for (int sr = 0; sr < 4; ++sr)
        for (int sc = 0; sc < 4; ++sc) {
          const double X = x0 + (c + (sc + 0.5) / 4) / ppm;
          const double v = (r + (sr + 0.5) / 4) / ppm;
          sum += value(X, y_up ? y1 - v : y0 + v);
        }
      b.pixels.at<uint8_t>(r, c) = uint8_t(sum / 16);
    }
  // Pixel coordinate = (X - x0) ppm - 0.5, and (y1 - Y) ppm - 0.5 or (Y - y0) ppm - 0.5.
  b.bitmap_from_board = y_up ? cv::Matx33d(ppm, 0, -x0 * ppm - 0.5, 0, -ppm, y1 * ppm - 0.5, 0, 0, 1)
                             : cv::Matx33d(ppm, 0, -x0 * ppm - 0.5, 0, ppm, -y0 * ppm - 0.5, 0, 0, 1);
  return b;
}

// Renders the board through `camera` at `cam_from_board`: an ideal pinhole
// picture at 3x the resolution (homography), then the lens distortion by
// remapping each distorted pixel to the ideal pixel it sees
// (Camera::UndistortPixel), then a 3 x 3 box filter down to the camera's size.
class Renderer {
 public:
  explicit Renderer(const Camera& camera) : camera_(camera) {
    const int W = 3 * camera.width, H = 3 * camera.height;
    map_x_ = cv::Mat(H, W, CV_32FC1);
    map_y_ = cv::Mat(H, W, CV_32FC1);
    for (int i = 0; i < H; ++i)
      for (int j = 0; j < W; ++j) {
        // Hi-res pixel centre j is low-res coordinate (j - 1) / 3.
        const auto ideal = camera.UndistortPixel({(j - 1) / 3.0, (i - 1) / 3.0});
        map_x_.at<float>(i, j) = ideal ? float(3 * ideal->x() + 1) : -1e6f;
        map_y_.at<float>(i, j) = ideal ? float(3 * ideal->y() + 1) : -1e6f;
      }
  }

  GreyImage Render(const BoardBitmap& board, const Rigid3d& cam_from_board) const {
    const Camera& c = camera_;
    const cv::Matx33d K3(3 * c.fx, 0, 3 * c.cx + 1, 0, 3 * c.fy, 3 * c.cy + 1, 0, 0, 1);
    const Eigen::Matrix3d& R = cam_from_board.R;
    const Eigen::Vector3d& t = cam_from_board.t;
    const cv::Matx33d Rt(R(0, 0), R(0, 1), t.x(), R(1, 0), R(1, 1), t.y(), R(2, 0), R(2, 1), t.z());
    const cv::Matx33d H = K3 * Rt * board.bitmap_from_board.inv();
    cv::Mat ideal, distorted, out;
    cv::warpPerspective(board.pixels, ideal, cv::Mat(H), map_x_.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                        cv::Scalar(110));
    cv::remap(ideal, distorted, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(110));
    cv::resize(distorted, out, cv::Size(c.width, c.height), 0, 0, cv::INTER_AREA);
    GreyImage g;
    g.width = out.cols;
    g.height = out.rows;
    g.pixels.assign(out.datastart, out.dataend);
    return g;
  }

 private:
  Camera camera_;
  cv::Mat map_x_, map_y_;
};

TEST(RenderedChessboard, RecoversTheCamera) {
  const Camera truth = TrueCamera();
  const ChessboardTarget board{9, 6, 0.025};
  const double s = board.square_m;
  // Squares from -s to 9 s (10 x 7), a white margin of one square around them.
  const BoardBitmap bitmap = DrawBoard(-2 * s, 10 * s, -2 * s, 7 * s, 4000, false, [&](double X, double Y) {
    if (X < -s || X >= 9 * s || Y < -s || Y >= 6 * s) return 235;
    const int i = int(std::floor(X / s)) + 1, j = int(std::floor(Y / s)) + 1;
    return (i + j) % 2 ? 235 : 20;
  });
  const Renderer renderer(truth);
  std::vector<ViewCorners> views;
  const auto poses = Poses({4 * s, 2.5 * s, 0}, 0.42, 12);
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back(FindChessboardCorners(renderer.Render(bitmap, poses[i]), board, Name("view", size_t(i))));
  CalibrationOptions options;
  options.min_corners = board.Corners();
  const Calibration cal = Calibrate(views, options);
  EXPECT_EQ(cal.used_views, 12u);
  // Rendered corners are good to a few hundredths of a pixel.
  EXPECT_LT(cal.rms_px, 0.1);
  EXPECT_NEAR(cal.camera.fx, truth.fx, 3e-3 * truth.fx);
  EXPECT_NEAR(cal.camera.fy, truth.fy, 3e-3 * truth.fy);
  EXPECT_NEAR(cal.camera.cx, truth.cx, 1.0);
  EXPECT_NEAR(cal.camera.cy, truth.cy, 1.0);
  EXPECT_NEAR(cal.camera.distortion[0], truth.distortion[0], 0.02);
  std::printf("rendered chessboard: fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f k2 %.4f, RMS %.3f px\n",
              cal.camera.fx, cal.camera.fy, cal.camera.cx, cal.camera.cy, cal.camera.distortion[0],
              cal.camera.distortion[1], cal.rms_px);
}

TEST(RenderedAprilgrid, RecoversTheCameraWithKalibrsLayout) {
  const Camera truth = TrueCamera();
  const AprilgridTarget grid{5, 4, 0.04, 0.3};
  const double size = grid.tag_size_m, pitch = (1 + grid.spacing) * size, cell = size / 8;
  std::vector<TagBitmap> tags;
  for (int id = 0; id < grid.cols * grid.rows; ++id) tags.push_back(DrawTag("tag36h11", id));
  const double x1 = (grid.cols - 1) * pitch + size, y1 = (grid.rows - 1) * pitch + size;
  const BoardBitmap bitmap =
      DrawBoard(-size, x1 + size, -size, y1 + size, 4000, true, [&](double X, double Y) {
        const int col = int(std::floor(X / pitch)), row = int(std::floor(Y / pitch));
        if (col < 0 || row < 0 || col >= grid.cols || row >= grid.rows) return 235;
        const double u = X - col * pitch, v = Y - row * pitch;
        if (u >= size || v >= size) return 235;
        // The tag's bitmap: 10 x 10 cells with its white border, row 0 at the top.
        const TagBitmap& tag = tags[size_t(row * grid.cols + col)];
        const int cx = int(u / cell) + 1, cy = 8 - int(v / cell);
        return tag.cells.at(cx, cy) ? 235 : 20;
      });
  const Renderer renderer(truth);
  TagDetectorOptions detector_options;
  detector_options.decimate = 1;
  const TagDetector detector(detector_options);
  std::vector<ViewCorners> views;
  const auto poses = Poses({x1 / 2, y1 / 2, 0}, 0.45, 12, true);
  for (size_t i = 0; i < poses.size(); ++i)
    views.push_back(
        FindAprilgridCorners(renderer.Render(bitmap, poses[i]), grid, detector, Name("view", size_t(i))));
  CalibrationOptions options;
  options.min_corners = 16;
  const Calibration cal = Calibrate(views, options);
  EXPECT_EQ(cal.used_views, 12u);
  // A wrong corner order or layout leaves residuals of many pixels.
  EXPECT_LT(cal.rms_px, 0.3);
  EXPECT_NEAR(cal.camera.fx, truth.fx, 5e-3 * truth.fx);
  EXPECT_NEAR(cal.camera.fy, truth.fy, 5e-3 * truth.fy);
  EXPECT_NEAR(cal.camera.cx, truth.cx, 2.0);
  EXPECT_NEAR(cal.camera.cy, truth.cy, 2.0);
  EXPECT_NEAR(cal.camera.distortion[0], truth.distortion[0], 0.03);
  // The same detections labelled as if the ids ran from the top-left (y
  // down), each tag's corners kept in the detector's order: no camera
  // explains them, which shows that the layout above is the one drawn.
  std::vector<ViewCorners> wrong = views;
  for (ViewCorners& v : wrong)
    for (Eigen::Vector3d& p : v.object_points) {
      const int row = int(std::floor(p.y() / pitch + 1e-9));
      p.y() += (grid.rows - 1 - 2 * row) * pitch;
    }
  const Calibration bad = Calibrate(wrong, options);
  EXPECT_GT(bad.rms_px, 1.0);
  std::printf(
      "rendered aprilgrid: fx %.2f fy %.2f cx %.2f cy %.2f k1 %.4f k2 %.4f, RMS %.3f px, %zu corners\n",
      cal.camera.fx, cal.camera.fy, cal.camera.cx, cal.camera.cy, cal.camera.distortion[0],
      cal.camera.distortion[1], cal.rms_px, cal.used_corners);
  std::printf("  rows numbered from the top instead: RMS %.2f px\n", bad.rms_px);
}

}  // namespace
}  // namespace lumiere
