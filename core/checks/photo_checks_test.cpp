// The checks that flag a photo recovery cannot trust: noise through the
// response curve and the curve's error the paper shows
// (core/checks/radiometric_check.h), and the model's edges against the photo's
// (core/checks/edge_alignment.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/checks/edge_alignment.h"
#include "core/checks/radiometric_check.h"
#include "core/checks/usable_mask.h"

namespace lumiere {
namespace {

// An 8-bit sRGB photo of one flat object (index 1) at the given linear value,
// with Gaussian noise of `sigma_codes` on the codes, rounded and clipped;
// pixels with a code at 255 are saturated (not fitted), as the pipeline's.
struct NoisyPhoto {
  Image values;
  ImageHeader header;
  IndexMap map;
  std::vector<uint8_t> usable, saturated;
};
NoisyPhoto Noisy(double linear, double sigma_codes, unsigned seed) {
  NoisyPhoto p;
  const int w = 400, h = 200;
  p.values = Image(w, h, 3);
  p.header.width = w, p.header.height = h, p.header.channels = 3, p.header.bits = 8, p.header.format = "png";
  p.map.width = w, p.map.height = h;
  p.map.ids.assign(size_t(w) * h, 1);
  p.usable.assign(size_t(w) * h, 1);
  p.saturated.assign(size_t(w) * h, 0);
  const double code =
      255.0 * (linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1 / 2.4) - 0.055);
  std::mt19937 random(seed);
  std::normal_distribution<double> noise(0.0, sigma_codes);
  // The right half a mid-grey second object (index 2, code 128): the
  // photo's noise is measured where no code clips, as in a room.
  for (size_t i = 0; i < p.usable.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      const bool right = int(i % w) >= w / 2;
      if (right) p.map.ids[i] = 2;
      const double v = std::clamp(std::round((right ? 128 : code) + noise(random)), 0.0, 255.0);
      p.values.pixels[3 * i + c] = float(v / 255.0);
      if (v >= 255) p.saturated[i] = 1;
    }
  return p;
}

// The mean linear value the pipeline would measure on the usable pixels.
double MeasuredMean(const NoisyPhoto& p, const Response& response) {
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < p.usable.size(); ++i)
    if (!p.saturated[i] && p.map.ids[i] == 1) sum += response.ToLinear(p.values.pixels[3 * i], 0), ++n;
  return sum / double(n);
}

TEST(NoiseBias, PredictsTheBiasNoiseLeftOnAnObjectsMean) {
  const SrgbResponse srgb;
  // Dark (clipping at 0 and the curve), mid-grey, and bright (saturated codes
  // dropped): the bias the noise left, against the one predicted from the
  // noisy photo alone.
  for (double linear : {0.01, 0.05, 0.2, 0.8}) {
    const NoisyPhoto p = Noisy(linear, 20, 7);
    const NoiseBias b = MeasureNoiseBias(p.values, p.header, srgb, 0.0, p.map, p.usable, p.saturated, 2, {});
    ASSERT_TRUE(b.measured);
    EXPECT_NEAR(b.sigma * 255, 20, 1.5) << linear;  // the estimator's own spread: a few percent
    const double actual = MeasuredMean(p, srgb) / linear - 1;
    const double predicted = b.objects[0].noise_bias[0];
    // Second order in sigma: within a quarter of the bias, or 0.3% where it is small.
    EXPECT_NEAR(predicted, actual, std::max(0.25 * std::abs(actual), 0.003))
        << "linear " << linear << ": actual " << actual << ", predicted " << predicted;
    EXPECT_GT(std::abs(actual), 0.005) << linear;  // 20 codes do move every one of these
  }
}

TEST(NoiseBias, NoNoiseNoBias) {
  const SrgbResponse srgb;
  const NoisyPhoto p = Noisy(0.1, 0, 1);
  const NoiseBias b = MeasureNoiseBias(p.values, p.header, srgb, 0.0, p.map, p.usable, p.saturated, 2, {});
  ASSERT_TRUE(b.measured);
  EXPECT_EQ(b.sigma, 0);
  EXPECT_NEAR(b.objects[0].noise_bias[0], 0, 1e-12);
  EXPECT_NEAR(b.objects[0].mean_linear[0], 0.1, 0.002);  // one code of sRGB at 0.1 is 0.3%
}

TEST(NoiseBias, FloatFramesHaveNoCodes) {
  const LinearResponse linear;
  NoisyPhoto p = Noisy(0.1, 10, 3);
  p.header.is_float = true, p.header.bits = 32;
  const NoiseBias b = MeasureNoiseBias(p.values, p.header, linear, 0.0, p.map, p.usable, p.saturated, 2, {});
  EXPECT_FALSE(b.measured);
  EXPECT_EQ(b.objects[0].noise_bias, Eigen::Vector3d::Zero());
  EXPECT_GT(b.objects[0].pixels, 0u);  // the mean is still measured
}

// The code slope is d(mean g) / d(code) over mean g, as the least squares
// weigh it: 1 / v for a linear response at code v, g'(v) / g(v) for sRGB.
TEST(NoiseBias, TheCodeSlopeIsTheCurvesRelativeSlope) {
  const LinearResponse linear;
  const SrgbResponse srgb;
  const NoisyPhoto p = Noisy(0.2, 0, 1);  // code 124 (sRGB of 0.2)
  const double v = std::round(255.0 * (1.055 * std::pow(0.2, 1 / 2.4) - 0.055)) / 255.0;
  const NoiseBias b = MeasureNoiseBias(p.values, p.header, linear, 0.0, p.map, p.usable, p.saturated, 2, {});
  // The clean codes' histogram holds a quarter code a bin.
  EXPECT_NEAR(b.objects[0].code_slope[0], 1 / v, 0.01 / v);
  const NoiseBias s = MeasureNoiseBias(p.values, p.header, srgb, 0.0, p.map, p.usable, p.saturated, 2, {});
  const double g = srgb.ToLinear(v, 0), dg = (srgb.ToLinear(v + 1e-4, 0) - srgb.ToLinear(v - 1e-4, 0)) / 2e-4;
  EXPECT_NEAR(s.objects[0].code_slope[1], dg / g, 0.01 * dg / g);
}

// IJG's quality-50 tables (DC steps 16, 17, 17): a block's mean within 1
// code of luma and 17 / 16 of each chroma, through JFIF's conversion.
TEST(CodingCheck, BoundsEachChannelByTheHalfSteps) {
  JpegCoding coding;
  coding.colour = JpegCoding::Colour::kYCbCr, coding.components = 3, coding.dc_step = {16, 17, 17};
  const Eigen::Vector3d bound = CodingCodeBound(coding);
  const double cb = 17.0 / 16, cr = 17.0 / 16;
  EXPECT_NEAR(bound[0], 1 + 1.402 * cr, 1e-12);
  EXPECT_NEAR(bound[1], 1 + 0.344136 * cb + 0.714136 * cr, 1e-12);
  EXPECT_NEAR(bound[2], 1 + 1.772 * cb, 1e-12);
  CodeStatistics stats;
  stats.code_slope = {2.0, 3.0, 4.0};
  const Eigen::Vector3d rd(0.5, 0.4, 0.3);
  const double expected =
      std::sqrt((std::pow(0.5 * 2 * bound[0] / 255, 2) + std::pow(0.4 * 3 * bound[1] / 255, 2) +
                 std::pow(0.3 * 4 * bound[2] / 255, 2)) /
                3);
  EXPECT_NEAR(CodingRdError(stats, coding, rd), expected, 1e-12);
  // A grey JPEG has its luma only, an RGB one each channel's own step; CMYK is not derived.
  JpegCoding grey;
  grey.colour = JpegCoding::Colour::kGrey, grey.components = 1, grey.dc_step = {16, 0, 0};
  EXPECT_EQ(CodingCodeBound(grey), Eigen::Vector3d::Constant(1.0));
  JpegCoding rgb;
  rgb.colour = JpegCoding::Colour::kRgb, rgb.components = 3, rgb.dc_step = {16, 32, 48};
  EXPECT_EQ(CodingCodeBound(rgb), Eigen::Vector3d(1, 2, 3));
  JpegCoding cmyk;
  cmyk.colour = JpegCoding::Colour::kOther, cmyk.components = 3, cmyk.dc_step = {16, 17, 17};
  EXPECT_TRUE(CodingCodeBound(cmyk).array().isNaN().all());
}

TEST(CurveCheck, TakesTheBlackPapersErrorForEveryObjects) {
  PaperCheck paper;
  paper.measured = true, paper.white_albedo = 0.8, paper.black_albedo = 0.04;
  paper.ratio = 1.12;  // the black cells 12% brighter than the white cells' scale says
  const CurveCheck curve = CheckCurve(paper, NoiseBias{});
  ASSERT_TRUE(curve.measured);
  EXPECT_EQ(curve.noise_ratio, 1);
  EXPECT_NEAR(curve.relative_error, 0.12, 1e-12);
  const Eigen::Vector3d rd(0.6, 0.08, 0.06);
  EXPECT_NEAR(CurveRdError(curve, rd), 0.12 * std::sqrt((0.36 + 0.0064 + 0.0036) / 3), 1e-12);
  // Within two standard errors of the ratio is not taken as the chain's.
  paper.ratio_stderr = 0.05;
  EXPECT_NEAR(CheckCurve(paper, NoiseBias{}).relative_error, 0.02, 1e-12);
  paper.ratio_stderr = 0.07;
  EXPECT_EQ(CheckCurve(paper, NoiseBias{}).relative_error, 0);
  PaperCheck unmeasured;
  EXPECT_FALSE(CheckCurve(unmeasured, NoiseBias{}).measured);
  EXPECT_EQ(CurveRdError(CheckCurve(unmeasured, NoiseBias{}), rd), 0);
}

TEST(CurveCheck, TheNoisesOwnPartIsNotTakenForACurve) {
  PaperCheck paper;
  paper.measured = true, paper.white_albedo = 0.8, paper.black_albedo = 0.04;
  NoiseBias noise;
  noise.measured = true;
  noise.white.pixels = noise.black.pixels = 100;
  noise.white.mean_linear = Eigen::Vector3d::Constant(0.5),
  noise.black.mean_linear = Eigen::Vector3d::Constant(0.025);
  noise.white.noise_bias = Eigen::Vector3d::Constant(0.01),
  noise.black.noise_bias = Eigen::Vector3d::Constant(0.2);
  paper.ratio = 1.2 / 1.01;  // all of it the noise's
  const CurveCheck curve = CheckCurve(paper, noise);
  EXPECT_NEAR(curve.noise_ratio, 1.2 / 1.01, 1e-12);
  EXPECT_NEAR(curve.relative_error, 0, 1e-12);
  paper.ratio = 1.1 * 1.2 / 1.01;  // and a tenth more from the curve
  EXPECT_NEAR(CheckCurve(paper, noise).relative_error, 0.1, 1e-12);
}

// Rectangles of distinct grey levels on a background, and the photo of them
// moved by (dx, dy) pixels (4 x 4 supersampled, so fractional moves are
// area-weighted as a camera's pixels are).
struct Scene2d {
  IndexMap map;
  Image photo;
};
Scene2d Rectangles(double dx, double dy) {
  const int w = 160, h = 120;
  struct Box {
    double x0, y0, x1, y1;
    uint16_t id;
    float grey;
  };
  const Box boxes[] = {{20, 15, 70, 60, 2, 0.6f}, {85, 30, 140, 100, 3, 0.15f}, {30, 70, 75, 110, 4, 0.35f}};
  auto id_at = [&](double x, double y) -> std::pair<uint16_t, float> {
    for (const Box& b : boxes)
      if (x >= b.x0 && x < b.x1 && y >= b.y0 && y < b.y1) return {b.id, b.grey};
    return {1, 0.05f};
  };
  Scene2d s;
  s.map.width = w, s.map.height = h;
  s.map.ids.resize(size_t(w) * h);
  s.photo = Image(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      s.map.ids[size_t(y) * w + x] = id_at(x + 0.5, y + 0.5).first;
      double sum = 0;
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) sum += id_at(x + (i + 0.5) / 4 - dx, y + (j + 0.5) / 4 - dy).second;
      for (int c = 0; c < 3; ++c) s.photo.at(x, y, c) = float(sum / 16);
    }
  return s;
}

TEST(EdgeAlignment, FindsWhereThePhotosEdgesAre) {
  for (auto [dx, dy] : {std::pair{0.0, 0.0}, {3.0, -2.0}, {-5.0, 1.0}, {1.5, 0.0}, {0.0, -2.5}}) {
    const Scene2d s = Rectangles(dx, dy);
    const EdgeAlignment a = MeasureEdgeAlignment(s.photo, s.map);
    ASSERT_TRUE(a.measured);
    EXPECT_FALSE(a.at_window);
    EXPECT_NEAR(a.dx, dx, 0.3) << dx << ", " << dy;
    EXPECT_NEAR(a.dy, dy, 0.3) << dx << ", " << dy;
  }
}

TEST(EdgeAlignment, AnOffsetBeyondItsWindowIsNotTakenForAligned) {
  const Scene2d s = Rectangles(12, 0);
  const EdgeAlignment a = MeasureEdgeAlignment(s.photo, s.map, 8);
  ASSERT_TRUE(a.measured);
  // Wherever the window's best lies, it is not taken for an aligned photo.
  EXPECT_GT(a.Offset(), 2);
}

TEST(EdgeAlignment, AFlatPhotoMeasuresNothing) {
  Scene2d s = Rectangles(0, 0);
  std::fill(s.photo.pixels.begin(), s.photo.pixels.end(), 0.3f);
  EXPECT_FALSE(MeasureEdgeAlignment(s.photo, s.map).measured);
  IndexMap one = s.map;
  std::fill(one.ids.begin(), one.ids.end(), 1);  // no contour
  EXPECT_FALSE(MeasureEdgeAlignment(Rectangles(0, 0).photo, one).measured);
}

TEST(JpegBlocks, DropsTheBlocksAnEdgeCrossesAndKeepsSmallObjects) {
  // 64 x 32: object 1 left of x = 20, object 2 right of it, object 3 a 4 x 4
  // patch at (50, 4) inside object 2's area.
  IndexMap map;
  map.width = 64, map.height = 32;
  map.ids.resize(size_t(64) * 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x)
      map.ids[size_t(y) * 64 + x] = x < 20 ? 1 : (x >= 50 && x < 54 && y >= 4 && y < 8 ? 3 : 2);
  std::vector<uint8_t> usable(map.ids.size(), 1);
  const size_t dropped = DropCompressionBlocks(map, 16, 8, &usable);
  auto at = [&](int x, int y) { return usable[size_t(y) * 64 + x]; };
  // Columns 16-31 hold the edge at x = 20; 0-15 see object 1 alone but the
  // pixel around the block reaches x = 16, still object 1: kept.
  EXPECT_EQ(at(3, 3), 1);
  EXPECT_EQ(at(16, 3), 0);
  EXPECT_EQ(at(31, 30), 0);
  EXPECT_EQ(at(40, 20), 1);  // block 32-47 x 16-31: object 2 alone
  // Object 3 (16 pixels) would lose all of them: it keeps them; its block's
  // pixels of object 2 are dropped.
  EXPECT_EQ(at(51, 5), 1);
  EXPECT_EQ(at(60, 2), 0);
  size_t zeros = 0;
  for (uint8_t u : usable) zeros += !u;
  EXPECT_EQ(dropped, zeros);
}

// 48 x 16 codes (normalised), three 16 x 16 blocks: a clipped pixel at
// (5, 5) in the first; the second all at 250 / 255 but for a clipped pixel
// at (32, 8), the third's first column, one around the second block.
TEST(JpegBlocks, CountsNearCeilingPixelsInClippedBlocksAsClipped) {
  Image codes(48, 16, 3, 200.f / 255);
  std::vector<uint8_t> saturated(48 * 16, 0);
  auto at = [&](int x, int y) { return size_t(y) * 48 + x; };
  saturated[at(5, 5)] = 1;
  codes.at(6, 5, 1) = 1 - 7.f / 255;  // 7 codes under the ceiling in one channel: clipped
  codes.at(7, 5, 0) = 1 - 9.f / 255;  // 9: a measurement
  for (int y = 0; y < 16; ++y)
    for (int x = 16; x < 32; ++x)
      for (int c = 0; c < 3; ++c) codes.at(x, y, c) = 250.f / 255;
  saturated[at(32, 8)] = 1;
  const std::vector<uint8_t> clipped = ClippedBlocks(saturated, codes, 1.0, 16);
  EXPECT_EQ(clipped[at(5, 5)], 1);
  EXPECT_EQ(clipped[at(6, 5)], 1);
  EXPECT_EQ(clipped[at(7, 5)], 0);
  EXPECT_EQ(clipped[at(0, 0)], 0);   // 200: far under the ceiling
  EXPECT_EQ(clipped[at(20, 3)], 1);  // the clipped pixel at x = 32 is one around this block
  EXPECT_EQ(clipped[at(40, 8)], 0);  // its own block's other pixels are at 200
  size_t count = 0;
  for (uint8_t v : clipped) count += v;
  EXPECT_EQ(count, 2u + 16 * 16 + 1);
}

}  // namespace
}  // namespace lumiere
