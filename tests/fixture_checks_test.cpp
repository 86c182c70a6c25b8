// Checks of the fixtures' renderer settings against closed forms.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "core/io/image_io.h"

namespace lumiere {
namespace {

std::string Fixture(const std::string& path) {
  const char* source = std::getenv("LUMIERE_SOURCE_DIR");
  return std::string(source ? source : ".") + "/fixtures/" + path;
}

// The furnace: a closed box whose every surface emits E and reflects rho
// gives B = E / (1 - rho) everywhere; with rho = 0.5, B = 2E. Cycles must
// reach it within 0.5% (enough bounces, no clamping).
TEST(Fixtures, FurnaceGivesTwiceTheEmission) {
  std::ifstream in(Fixture("furnace/truth.json"));
  ASSERT_TRUE(in);
  const auto truth = nlohmann::json::parse(in);
  const double E = truth["materials"]["floor"]["Ke"][0];
  const double rho = truth["materials"]["floor"]["rd"][0];
  const double expected = E / (1 - rho) * truth["render"]["exposure_scale"].get<double>();
  const Image image = ReadImageRgb(Fixture("furnace/bundle/frames/frame0.exr"), "frame0.exr");
  double sum = 0;
  for (float v : image.pixels) sum += v;
  const double mean = sum / image.pixels.size();
  RecordProperty("furnace_mean", std::to_string(mean));
  EXPECT_NEAR(mean / expected, 1.0, 0.005) << "mean " << mean << ", expected " << expected;
}

}  // namespace
}  // namespace lumiere
