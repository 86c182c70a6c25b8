#include "core/geometry/camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>
#include <vector>

namespace lumiere {
namespace {

Camera TestCamera() {
  Camera c;
  c.width = 640, c.height = 480;
  c.fx = 500, c.fy = 505, c.cx = 319.5, c.cy = 241.0;
  c.distortion = {-0.21, 0.05, 0.001, -0.0015, 0.01};
  return c;
}

std::vector<Eigen::Vector3d> PointsInView(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-0.55, 0.55), z(0.5, 6.0);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    const double depth = z(rng);
    points.emplace_back(xy(rng) * depth, xy(rng) * depth * 0.75, depth);
  }
  return points;
}

// OpenCV's projectPoints is the reference implementation of the model.
TEST(Camera, ProjectMatchesOpenCv) {
  const Camera camera = TestCamera();
  const auto points = PointsInView(200);
  std::vector<cv::Point3d> cv_points;
  for (const auto& p : points) cv_points.emplace_back(p.x(), p.y(), p.z());
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const std::vector<double> dist(camera.distortion.begin(), camera.distortion.end());
  std::vector<cv::Point2d> expected;
  cv::projectPoints(cv_points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, expected);
  for (size_t i = 0; i < points.size(); ++i) {
    const auto pixel = camera.Project(points[i]);
    ASSERT_TRUE(pixel);
    EXPECT_NEAR(pixel->x(), expected[i].x, 1e-9);
    EXPECT_NEAR(pixel->y(), expected[i].y, 1e-9);
  }
}

TEST(Camera, UndistortPixelMatchesOpenCv) {
  const Camera camera = TestCamera();
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  const std::vector<double> dist(camera.distortion.begin(), camera.distortion.end());
  std::vector<cv::Point2d> pixels, undistorted;
  for (int y = 0; y < camera.height; y += 40)
    for (int x = 0; x < camera.width; x += 40) pixels.emplace_back(x, y);
  cv::undistortPoints(pixels, undistorted, K, dist, cv::noArray(), K,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  for (size_t i = 0; i < pixels.size(); ++i) {
    const auto mine = camera.UndistortPixel({pixels[i].x, pixels[i].y});
    ASSERT_TRUE(mine);
    // OpenCV iterates a fixed-point scheme; both agree to well under 1e-3 px.
    EXPECT_NEAR(mine->x(), undistorted[i].x, 1e-3);
    EXPECT_NEAR(mine->y(), undistorted[i].y, 1e-3);
  }
}

TEST(Camera, UnprojectInvertsProject) {
  const Camera camera = TestCamera();
  for (const auto& p : PointsInView(200)) {
    const auto pixel = camera.Project(p);
    ASSERT_TRUE(pixel);
    const auto ray = camera.Unproject(*pixel);
    ASSERT_TRUE(ray);
    EXPECT_NEAR(ray->x(), p.x() / p.z(), 1e-10);
    EXPECT_NEAR(ray->y(), p.y() / p.z(), 1e-10);
    EXPECT_EQ(ray->z(), 1.0);
  }
}

TEST(Camera, PointsBehindTheCameraDoNotProject) {
  const Camera camera = TestCamera();
  EXPECT_FALSE(camera.Project({0.1, 0.2, -1.0}));
  EXPECT_FALSE(camera.Project({0.1, 0.2, 0.0}));
}

TEST(Camera, PinholeCentreAndFieldOfView) {
  Camera c;
  c.width = 640, c.height = 480, c.fx = c.fy = 320, c.cx = 319.5, c.cy = 239.5;
  EXPECT_FALSE(c.HasDistortion());
  const auto pixel = c.Project({0, 0, 2});
  ASSERT_TRUE(pixel);
  EXPECT_DOUBLE_EQ(pixel->x(), 319.5);
  EXPECT_DOUBLE_EQ(pixel->y(), 239.5);
  EXPECT_NEAR(c.FieldOfViewXDegrees(), 90.0, 1e-9);  // 2 atan(320 / 320)
}

}  // namespace
}  // namespace lumiere
