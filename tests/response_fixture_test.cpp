// The bracket fixture (fixtures/room_bracket): the merged radiance against
// the Cycles EXR it was made from, and the recovered curve against
// truth.json, through the same library calls as `lumiere response`.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "calib/bracket.h"
#include "core/io/image_io.h"

namespace lumiere {
namespace {

std::string Fixture(const std::string& path) {
  const char* source = std::getenv("LUMIERE_SOURCE_DIR");
  return std::string(source ? source : ".") + "/fixtures/" + path;
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[size_t(q * (v.size() - 1))];
}

// Tolerances (docs/radiometry.md): the curve within 3% at every code in
// 16..240 from the 8th above the darkest measured one (those are seen by a
// few samples of the longest exposure only, and the smoothness term still
// pulls them towards its extrapolation: 8-16% off at the darkest code); the
// merge within 2% median and 8% at the 95th percentile, which includes the
// normalisation at code 255 (a shift of the whole curve) and the bracket's
// own quantisation and noise in the darkest corners.
TEST(ResponseFixture, RoomBracketCurveAndMerge) {
  std::ifstream in(Fixture("room_bracket/truth.json"));
  ASSERT_TRUE(in);
  const auto truth = nlohmann::json::parse(in);
  const Bundle bundle = LoadBundle(Fixture("room_bracket/bundle"));
  const BundleBracket bracket = LoadBracket(bundle);
  ASSERT_EQ(bracket.bracket.exposures.size(), 5u);
  ASSERT_TRUE(bracket.scale_per_exposure);
  const RecoveredResponse response = RecoverResponse(bracket.bracket, {});

  double worst = 0;
  for (int c = 0; c < 3; ++c)
    for (int z = std::max(16, response.measured_codes[c][0] + 8);
         z <= std::min(240, response.measured_codes[c][1]); ++z)
      worst = std::max(
          worst, std::abs(response.Linear(z, c) / truth["response"]["linear_of_code"][z].get<double>() - 1));
  RecordProperty("curve_max_relative_error", std::to_string(worst));
  EXPECT_LT(worst, 0.03);

  MergedBracket merged = MergeBracket(bracket.bracket, response);
  const Image exr = ReadImageRgb(Fixture("room_diffuse/bundle/frames/frame0.exr"), "frame0.exr");
  const double source_scale = truth["bracket"]["source_exposure_scale"];
  std::vector<double> errors, luminance_errors;
  size_t skipped_dark = 0;
  for (size_t p = 0; p < merged.saturated.size(); ++p) {
    if (merged.saturated[p] || merged.black[p]) continue;
    for (int c = 0; c < 3; ++c) {
      const double want = exr.pixels[p * 3 + c] / source_scale;
      const double got = merged.radiance.pixels[p * 3 + c] / *bracket.scale_per_exposure;
      if (want <= 0) {
        ++skipped_dark;
        continue;
      }
      errors.push_back(std::abs(got / want - 1));
    }
  }
  const double median = Quantile(errors, 0.5), p95 = Quantile(errors, 0.95);
  RecordProperty("merge_median_relative_error", std::to_string(median));
  RecordProperty("merge_p95_relative_error", std::to_string(p95));
  RecordProperty("saturated_in_all_frames", std::to_string(merged.saturated_pixels));
  std::printf(
      "curve: max relative error %.4f over codes 16..240; merge: median %.4f, 95th percentile %.4f over %zu "
      "values; saturated in all frames %zu, black in all %zu, zero-radiance values skipped %zu\n",
      worst, median, p95, errors.size(), merged.saturated_pixels, merged.black_pixels, skipped_dark);
  EXPECT_LT(median, 0.02);
  EXPECT_LT(p95, 0.08);
  // The light is out of view: at 2^-2 nothing clips (truth.json counts the clipped values).
  EXPECT_EQ(merged.saturated_pixels, 0u);
  EXPECT_EQ(truth["bracket"]["exposures"][0]["clipped_values"].get<int>(), 0);
}

}  // namespace
}  // namespace lumiere
