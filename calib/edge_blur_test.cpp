// The blur measured at a tag's edges against pictures drawn in closed form: a
// black square on white paper, blurred by a Gaussian of known sigma and
// integrated over each pixel's area.
#include "calib/edge_blur.h"

#include <gtest/gtest.h>

#include <cmath>

namespace lumiere {
namespace {

// The integral of the normal CDF: d/dz (z Phi(z) + phi(z)) = Phi(z).
double H(double z) {
  return z * 0.5 * std::erfc(-z / std::sqrt(2.0)) + std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI);
}

// The fraction of the pixel centred at 0 (unit width) to the left of an edge
// at u, blurred by sigma: the box-integrated step.
double Covered(double u, double sigma) {
  if (sigma == 0) return std::clamp(u + 0.5, 0.0, 1.0);
  return sigma * (H((u + 0.5) / sigma) - H((u - 0.5) / sigma));
}

struct Scene {
  TagSet tags;
  Registration registration;
  GreyImage linear;
};

// A 0.2 m tag 1 m in front of a camera of fx = 500 (100 px wide), its edges
// at fractional pixel positions; black 20, white 200 (linear, 8-bit).
Scene DrawTag(double sigma) {
  Scene s;
  Camera& c = s.registration.camera;
  c.width = 200, c.height = 160;
  c.fx = c.fy = 500, c.cx = 99.5, c.cy = 79.5;
  s.registration.cam_from_world = Rigid3d();
  Tag tag;
  tag.id = 0;
  tag.size = 0.2;
  const Eigen::Vector3d centre(0.0137, -0.0091, 1.0);  // edges off the pixel grid
  // Corners bottom-left, bottom-right, top-right, top-left as seen (image y down);
  // the printed side faces the camera (-z).
  tag.corners = {centre + Eigen::Vector3d(-0.1, 0.1, 0), centre + Eigen::Vector3d(0.1, 0.1, 0),
                 centre + Eigen::Vector3d(0.1, -0.1, 0), centre + Eigen::Vector3d(-0.1, -0.1, 0)};
  s.tags.tags = {tag};
  TagFit fit;
  fit.id = 0;
  fit.used = true;
  s.registration.tags = {fit};
  const double x0 = c.cx + c.fx * (centre.x() - 0.1), x1 = c.cx + c.fx * (centre.x() + 0.1);
  const double y0 = c.cy + c.fy * (centre.y() - 0.1), y1 = c.cy + c.fy * (centre.y() + 0.1);
  s.linear.width = c.width, s.linear.height = c.height;
  s.linear.pixels.resize(size_t(c.width) * c.height);
  for (int y = 0; y < c.height; ++y)
    for (int x = 0; x < c.width; ++x) {
      const double inside = (Covered(x1 - x, sigma) - Covered(x0 - x, sigma)) *
                            (Covered(y1 - y, sigma) - Covered(y0 - y, sigma));
      s.linear.pixels[size_t(y) * c.width + x] = uint8_t(std::lround(200 - 180 * inside));
    }
  return s;
}

TEST(EdgeBlur, SharpEdgeIsThePixelsOwnSpread) {
  const Scene s = DrawTag(0);
  const auto blur = MeasureEdgeBlur(s.linear, s.tags, s.registration);
  ASSERT_TRUE(blur);
  EXPECT_EQ(blur->edges, 4u);
  EXPECT_LT(blur->sigma_px, 0.1);
}

TEST(EdgeBlur, RecoversAGaussianBlur) {
  for (double sigma : {0.5, 0.7, 1.0, 1.5}) {
    const Scene s = DrawTag(sigma);
    const auto blur = MeasureEdgeBlur(s.linear, s.tags, s.registration);
    ASSERT_TRUE(blur);
    EXPECT_NEAR(blur->sigma_px, sigma, 0.1) << "sigma " << sigma;
  }
}

TEST(EdgeBlur, UnusedOrUnseenTagsGiveNothing) {
  Scene s = DrawTag(0.7);
  s.registration.tags[0].used = false;
  EXPECT_FALSE(MeasureEdgeBlur(s.linear, s.tags, s.registration));
  s.registration.tags[0].used = true;
  s.registration.cam_from_world.t = Eigen::Vector3d(0, 0, -2);  // behind the camera
  EXPECT_FALSE(MeasureEdgeBlur(s.linear, s.tags, s.registration));
  // Just in front of the camera's plane: corners 10^5 px out, no band in the picture.
  s.registration.cam_from_world.t = Eigen::Vector3d(0, 0, -0.9995);
  EXPECT_FALSE(MeasureEdgeBlur(s.linear, s.tags, s.registration));
}

}  // namespace
}  // namespace lumiere
