// CheckPaper (core/inverse.h): the tags' black and white paper as a test of
// the radiometric chain, on pictures made here with a known answer.
#include "core/inverse.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace lumiere {
namespace {

constexpr double kWhite = 0.8, kBlack = 0.05;

// `white` + `black` paper pixels under irradiance H (varying from pixel to
// pixel, as across a tag), photographed at exposure `scale`; the black
// cells' values times `black_gain` (what a wrong response curve does to
// dark codes), plus Gaussian noise of `sigma`.
struct PaperScene {
  DiffuseRecovery diffuse;
  PhotometricReference paper;
};
PaperScene MakePaper(size_t white, size_t black, double scale, double black_gain, double sigma = 0) {
  PaperScene out;
  const size_t n = white + black;
  out.diffuse.radiance = Image(int(n), 1, 3);
  out.diffuse.final.pixel_irradiance.resize(n);
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);
  for (size_t k = 0; k < n; ++k) {
    const bool is_white = k < white;
    const double albedo = is_white ? kWhite : kBlack;
    const Eigen::Vector3f H(float(2 + k % 7), float(2.5 + k % 5), float(3 + k % 3));
    out.diffuse.final.pixel_irradiance[k] = H;
    for (int c = 0; c < 3; ++c) {
      double v = scale * albedo * H[c] / M_PI * (is_white ? 1.0 : black_gain);
      if (sigma > 0) v += noise(random);
      out.diffuse.radiance.pixels[3 * k + c] = float(v);
    }
    out.paper.pixels.push_back(k);
    out.paper.albedo.push_back(albedo);
    out.paper.tag.push_back(0);
  }
  return out;
}

TEST(CheckPaper, AgreeingCellsPassWhateverTheExposure) {
  for (double scale : {0.3, 1.0, 40.0}) {
    const PaperScene s = MakePaper(400, 400, scale, 1.0);
    const PaperCheck check = CheckPaper(s.diffuse, s.paper, 64);
    ASSERT_TRUE(check.measured);
    EXPECT_NEAR(check.white_scale, scale, 1e-5 * scale);
    EXPECT_NEAR(check.ratio, 1.0, 1e-5);
    EXPECT_LT(check.Error(), 1e-6);
    EXPECT_EQ(check.white_pixels, 400u);
    EXPECT_EQ(check.black_pixels, 400u);
    EXPECT_DOUBLE_EQ(check.white_albedo, kWhite);
    EXPECT_DOUBLE_EQ(check.black_albedo, kBlack);
  }
}

TEST(CheckPaper, BlackCellsOffByFortyPercentAreAnRdErrorOfTwoHundredths) {
  // Error = black albedo x |ratio - 1| = 0.05 x 0.4: issue 6's rd goal.
  const PaperScene s = MakePaper(300, 500, 2.0, 1.4);
  const PaperCheck check = CheckPaper(s.diffuse, s.paper, 64);
  ASSERT_TRUE(check.measured);
  EXPECT_NEAR(check.ratio, 1.4, 1e-5);
  EXPECT_NEAR(check.Error(), 0.02, 1e-6);
  const PaperScene dark = MakePaper(300, 500, 2.0, 0.7);
  EXPECT_NEAR(CheckPaper(dark.diffuse, dark.paper, 64).Error(), 0.015, 1e-6);
}

TEST(CheckPaper, StandardErrorFollowsTheNoise) {
  // With noise sigma on every channel, the black scale's standard error is
  // sigma / sqrt(sum p^2), p = albedo S (least squares), relative to the white
  // scale: the estimate must match that closed form, and the ratio must stay
  // within a few of it.
  const double sigma = 0.002, scale = 1.0;
  const PaperScene s = MakePaper(2000, 2000, scale, 1.0, sigma);
  const PaperCheck check = CheckPaper(s.diffuse, s.paper, 64);
  ASSERT_TRUE(check.measured);
  double pp = 0;
  for (size_t k = 2000; k < 4000; ++k)
    for (int c = 0; c < 3; ++c) {
      const double p = kBlack * s.diffuse.final.pixel_irradiance[k][c] / M_PI;
      pp += p * p;
    }
  const double expected = sigma / std::sqrt(pp) / scale;
  EXPECT_NEAR(check.ratio_stderr, expected, 0.1 * expected);
  EXPECT_LT(std::abs(check.ratio - 1), 4 * expected);
}

TEST(CheckPaper, NotMeasuredWithoutEnoughOfBothCells) {
  const PaperScene few = MakePaper(400, 20, 1.0, 1.5);
  PaperCheck check = CheckPaper(few.diffuse, few.paper, 64);
  EXPECT_FALSE(check.measured);
  EXPECT_EQ(check.Error(), 0.0);
  EXPECT_EQ(check.black_pixels, 20u);

  PaperScene white_only = MakePaper(400, 0, 1.0, 1.0);
  EXPECT_FALSE(CheckPaper(white_only.diffuse, white_only.paper, 64).measured);

  // An emitter as the reference is no paper: nothing to check.
  PaperScene emitter = MakePaper(400, 400, 1.0, 1.5);
  emitter.paper.emission.assign(emitter.paper.pixels.size(), Eigen::Vector3d::Ones());
  EXPECT_FALSE(CheckPaper(emitter.diffuse, emitter.paper, 64).measured);

  EXPECT_FALSE(CheckPaper(emitter.diffuse, PhotometricReference{}, 64).measured);
}

TEST(CheckPaper, UnlitPaperIsNotMeasured) {
  PaperScene s = MakePaper(400, 400, 1.0, 1.0);
  for (Eigen::Vector3f& H : s.diffuse.final.pixel_irradiance) H.setZero();
  EXPECT_FALSE(CheckPaper(s.diffuse, s.paper, 64).measured);
}

}  // namespace
}  // namespace lumiere
