#include "calib/response_recovery.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

namespace lumiere {
namespace {

// A camera curve: linear value x in [0, 1] -> normalised code v in [0, 1].
using Curve = std::function<double(double)>;

double Gamma22(double x) { return std::pow(x, 1 / 2.2); }
// The bracket fixture's curve (fixtures/room_bracket): a gamma-2.2 encoding
// followed by a Naka-Rushton shoulder, v = (1 + a) y / (y + a), y = x^(1/2.2), a = 2.
double Shoulder(double x) {
  const double y = std::pow(x, 1 / 2.2);
  return 3 * y / (y + 2);
}
double Srgb(double x) { return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055; }

// The true g(z) = ln f^-1(z / 255), by bisection on the monotonic curve.
double TrueLogLinear(const Curve& f, int z) {
  double lo = 0, hi = 1;
  const double v = z / 255.0;
  for (int k = 0; k < 60; ++k) {
    const double m = 0.5 * (lo + hi);
    (f(m) < v ? lo : hi) = m;
  }
  return std::log(0.5 * (lo + hi));
}

struct Synthetic {
  Bracket bracket;
  Image truth;  // linear value per unit relative exposure
};

// A 256x128 view whose irradiance runs log-uniformly over 2^start..2^(start+span)
// from left to right (with a gentle vertical ripple and a colour cast), seen
// at exposures 2^-2..2^2 through `f`, with Gaussian sensor noise of sigma =
// sqrt(2e-5 x + (2e-4)^2) on the linear value x (shot and read noise), clipped
// to [0, 1] and quantised to 8 bits. `noise` scales the noise (0: none).
Synthetic MakeBracket(const Curve& f, double span, double start = -10, double noise = 1, unsigned seed = 1) {
  Synthetic s;
  Bracket& b = s.bracket;
  b.width = 256, b.height = 128;
  s.truth = Image(b.width, b.height, 3);
  const double cast[3] = {0.8, 1.0, 0.6};
  for (int y = 0; y < b.height; ++y)
    for (int x = 0; x < b.width; ++x)
      for (int c = 0; c < 3; ++c)
        s.truth.at(x, y, c) =
            float(cast[c] * std::exp2(start + span * (x + 0.5) / b.width) * (1 + 0.2 * std::sin(y * 0.1)));
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  for (int stop = -2; stop <= 2; ++stop) {
    Exposure e;
    e.relative_exposure = std::exp2(stop);
    for (float radiance : s.truth.pixels) {
      double x = radiance * e.relative_exposure;
      x += noise * normal(rng) * std::sqrt(2e-5 * x + 4e-8);
      const double v = f(std::clamp(x, 0.0, 1.0));
      e.codes.push_back(uint16_t(std::lround(255 * v)));
    }
    b.exposures.push_back(std::move(e));
  }
  return s;
}

struct CurveError {
  double max_relative = 0;  // max over codes of |linear / true - 1|
  double rms_relative = 0;
};

// Compares the recovered curve with the truth over codes [lo, hi].
CurveError Compare(const RecoveredResponse& r, const Curve& f, int lo, int hi) {
  CurveError e;
  double sum = 0;
  for (int c = 0; c < 3; ++c)
    for (int z = lo; z <= hi; ++z) {
      const double d = std::abs(std::exp(r.log_linear[c][z] - TrueLogLinear(f, z)) - 1);
      e.max_relative = std::max(e.max_relative, d);
      sum += d * d;
    }
  e.rms_relative = std::sqrt(sum / (3 * (hi - lo + 1)));
  return e;
}

// The recovered curve, normalised to 1 at code 255, matches the true one:
// within 2.5% at every code 32..240, 6% at codes 16..31 (one sample of code
// 16 is quantised to +/-7% in linear for a gamma of 2.2), RMS 1% over
// 16..240. Measured (3 seeds, docs/radiometry.md): at most 1.5%, 4.7%, 0.6%.
TEST(ResponseRecovery, RecoversKnownCurves) {
  for (const auto& [name, f] : std::vector<std::pair<std::string, Curve>>{
           {"gamma 2.2", Gamma22}, {"shoulder", Shoulder}, {"srgb", Srgb}}) {
    const Synthetic s = MakeBracket(f, 10);
    const RecoveredResponse r = RecoverResponse(s.bracket, {});
    const CurveError mid = Compare(r, f, 32, 240), low = Compare(r, f, 16, 31), all = Compare(r, f, 16, 240);
    RecordProperty(name + "_max", std::to_string(mid.max_relative));
    EXPECT_LT(mid.max_relative, 0.025) << name;
    EXPECT_LT(low.max_relative, 0.06) << name;
    EXPECT_LT(all.rms_relative, 0.01) << name;
    for (int c = 0; c < 3; ++c) {
      // The noise: 4.5% (0.065 stops) at x = 0.01, plus +/-0.5 code of quantisation.
      EXPECT_LT(r.rms_stops[c], 0.1) << name;
      EXPECT_GE(r.samples[c], 300) << name;
      for (int z = 1; z < 256; ++z) EXPECT_GE(r.log_linear[c][z], r.log_linear[c][z - 1]) << name;
    }
  }
}

// A bright scene: half of all measurements are clipped at 255 and the curve
// still comes back over the codes the bracket sees well (its darkest pixel
// reads code 43 in blue; below, g is the smoothness's extrapolation). Without the mask, those 255s would each
// claim an irradiance of f^-1(1) / dt and bend the top of g down.
TEST(ResponseRecovery, SaturatedSamplesAreNeverUsed) {
  // Six stops brighter: 2^-4..2^6.
  const Synthetic s = MakeBracket(Shoulder, 10, -4);
  size_t clipped = 0, total = 0;
  for (const Exposure& e : s.bracket.exposures)
    for (uint16_t z : e.codes) clipped += z >= 252, ++total;
  EXPECT_GT(double(clipped) / total, 0.45);
  const RecoveredResponse r = RecoverResponse(s.bracket, {});
  const CurveError e = Compare(r, Shoulder, 64, 240);
  EXPECT_LT(e.max_relative, 0.025);

  // Garbage in the masked codes (a clipped pixel that reads 252..255, a black
  // one 0..3) changes nothing: those codes are not measurements.
  Bracket garbage = s.bracket;
  std::mt19937 rng(7);
  for (Exposure& ex : garbage.exposures)
    for (uint16_t& z : ex.codes) {
      if (z >= 252)
        z = uint16_t(252 + rng() % 4);
      else if (z <= 3)
        z = uint16_t(rng() % 4);
    }
  const RecoveredResponse g = RecoverResponse(garbage, {});
  for (int c = 0; c < 3; ++c)
    for (int z = 4; z < 252; ++z) EXPECT_NEAR(g.log_linear[c][z], r.log_linear[c][z], 1e-9) << c << " " << z;
}

// Relative errors of the merge where some exposure is usable.
std::vector<double> MergeErrors(const Synthetic& s, const MergedBracket& m) {
  std::vector<double> errors;
  for (size_t p = 0; p < m.saturated.size(); ++p) {
    if (m.saturated[p] || m.black[p]) continue;
    for (int c = 0; c < 3; ++c)
      errors.push_back(std::abs(m.radiance.pixels[p * 3 + c] / s.truth.pixels[p * 3 + c] - 1));
  }
  std::sort(errors.begin(), errors.end());
  return errors;
}

// The merge over a 10-stop scene seen at 2^-2..2^2. Without noise, it is
// within 1% of the true irradiance (median) and 3% (95th percentile): what
// is left is the curve's error and the quantisation of the darkest pixels.
// With the noise, the median stays within 2%; the 95th percentile is the
// darkest pixels' noise (12% at x = 0.0023), not the method's.
TEST(ResponseRecovery, MergeMatchesTheTruth) {
  for (double noise : {0.0, 1.0}) {
    const Synthetic s = MakeBracket(Shoulder, 10, -10, noise);
    const MergedBracket m = MergeBracket(s.bracket, RecoverResponse(s.bracket, {}));
    const std::vector<double> errors = MergeErrors(s, m);
    ASSERT_GT(errors.size(), m.saturated.size() * 3 * 9 / 10);
    const double median = errors[errors.size() / 2], p95 = errors[errors.size() * 95 / 100];
    RecordProperty("merge_median_noise" + std::to_string(int(noise)), std::to_string(median));
    RecordProperty("merge_p95_noise" + std::to_string(int(noise)), std::to_string(p95));
    std::printf("noise %g: merge median %.4f, 95th percentile %.4f\n", noise, median, p95);
    EXPECT_LT(median, noise == 0 ? 0.01 : 0.02);
    if (noise == 0) {
      EXPECT_LT(p95, 0.03);
    }
  }
}

// A 24-stop scene (2^-20..2^4) exceeds the bracket at both ends: pixels
// saturated in every exposure are flagged and hold a lower bound; black ones
// are flagged too; neither is mistaken for a measurement.
TEST(ResponseRecovery, MergeFlagsWhatNoExposureMeasures) {
  const Synthetic wide = MakeBracket(Shoulder, 24, -20);
  const Synthetic s = MakeBracket(Shoulder, 10);  // the curve from a bracket that measures it
  const MergedBracket m = MergeBracket(wide.bracket, RecoverResponse(s.bracket, {}));
  size_t saturated_truth = 0;
  for (size_t p = 0; p < m.saturated.size(); ++p) {
    // Every channel's x beyond 1.02 at the shortest exposure (dt 1/4): saturated everywhere.
    bool all = true;
    for (int c = 0; c < 3; ++c) all &= wide.truth.pixels[p * 3 + c] * 0.25 > 1.02;
    saturated_truth += all;
    if (all) {
      EXPECT_TRUE(m.saturated[p]) << p;
    }
    if (!m.saturated[p]) continue;
    for (int c = 0; c < 3; ++c) EXPECT_LE(m.radiance.pixels[p * 3 + c], wide.truth.pixels[p * 3 + c] * 1.05);
  }
  EXPECT_GT(saturated_truth, 0u);
  EXPECT_GE(m.saturated_pixels, saturated_truth);
  EXPECT_GT(m.black_pixels, 0u);
  for (size_t p = 0; p < m.black.size(); ++p) {
    if (!m.black[p]) continue;
    // Black in every exposure: below code 4 at dt 4, x < ~1e-4 (noise sigma 2e-4).
    const float* t = &wide.truth.pixels[p * 3];
    EXPECT_LT(std::min({t[0], t[1], t[2]}) * 4, 5e-4) << p;
  }
}

TEST(ResponseRecovery, RejectsBadBrackets) {
  Synthetic s = MakeBracket(Gamma22, 10);
  Bracket one = s.bracket;
  one.exposures.resize(1);
  EXPECT_THROW(RecoverResponse(one, {}), std::invalid_argument);
  Bracket same = s.bracket;
  for (Exposure& e : same.exposures) e.relative_exposure = 1;
  EXPECT_THROW(RecoverResponse(same, {}), std::invalid_argument);
  Bracket dark = s.bracket;
  for (Exposure& e : dark.exposures) std::fill(e.codes.begin(), e.codes.end(), 0);
  EXPECT_THROW(RecoverResponse(dark, {}), std::invalid_argument);
  ResponseRecoveryOptions bad;
  bad.lambda = -1;
  EXPECT_THROW(RecoverResponse(s.bracket, bad), std::invalid_argument);
}

// The response file has the spec's fields and maps the top code to 1.
TEST(ResponseRecovery, WritesTheSpecResponseFile) {
  const RecoveredResponse r = RecoverResponse(MakeBracket(Gamma22, 10).bracket, {});
  const nlohmann::json j = r.ToResponseFile();
  EXPECT_EQ(j["bits"], 8);
  EXPECT_EQ(j["saturation_code"], 252);
  ASSERT_EQ(j["channels"].size(), 3u);
  for (const auto& table : j["channels"]) {
    ASSERT_EQ(table.size(), 256u);
    EXPECT_DOUBLE_EQ(table[255].get<double>(), 1.0);
  }
}

}  // namespace
}  // namespace lumiere
