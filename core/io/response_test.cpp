#include "core/io/response.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/base/error.h"

namespace lumiere {
namespace {

TEST(Response, SrgbIsTheIecCurve) {
  const SrgbResponse srgb;
  EXPECT_DOUBLE_EQ(srgb.ToLinear(0, 0), 0);
  EXPECT_DOUBLE_EQ(srgb.ToLinear(1, 0), 1);
  EXPECT_DOUBLE_EQ(srgb.ToLinear(0.04, 1), 0.04 / 12.92);  // linear toe
  // 0.5 -> ((0.5 + 0.055) / 1.055)^2.4 = 0.21404114...
  EXPECT_NEAR(srgb.ToLinear(0.5, 2), 0.214041140, 1e-9);
  // The two pieces meet at the threshold.
  EXPECT_NEAR(0.04045 / 12.92, std::pow((0.04045 + 0.055) / 1.055, 2.4), 1e-7);
}

TEST(Response, GammaAndLinear) {
  EXPECT_DOUBLE_EQ(GammaResponse(2.2).ToLinear(0.5, 0), std::pow(0.5, 2.2));
  EXPECT_DOUBLE_EQ(LinearResponse().ToLinear(0.25, 0), 0.25);
  EXPECT_EQ(MakeAnalyticResponse("gamma:1.8")->Name(), "gamma:1.8");
  EXPECT_EQ(MakeAnalyticResponse("srgb")->Name(), "srgb");
  EXPECT_EQ(MakeAnalyticResponse("frames/response.json"), nullptr);
  EXPECT_THROW(MakeAnalyticResponse("gamma:-1"), std::invalid_argument);
  EXPECT_THROW(MakeAnalyticResponse("gamma:x"), std::invalid_argument);
}

nlohmann::json Table(int bits, int saturation) {
  nlohmann::json j;
  j["bits"] = bits;
  const int codes = 1 << bits;
  nlohmann::json channels = nlohmann::json::array();
  for (int c = 0; c < 3; ++c) {
    nlohmann::json t = nlohmann::json::array();
    for (int i = 0; i < codes; ++i) t.push_back((c + 1) * double(i * i) / ((codes - 1) * (codes - 1)));
    channels.push_back(t);
  }
  j["channels"] = channels;
  j["saturation_code"] = saturation;
  return j;
}

TEST(Response, TableLooksUpCodes) {
  const nlohmann::json j = Table(4, 14);
  const TableResponse table(JsonField(j, "r.json"), "r.json");
  EXPECT_EQ(table.Bits(), 4);
  // Code 5 of a 4-bit image is v = 5 / 15.
  EXPECT_DOUBLE_EQ(table.ToLinear(5.0 / 15, 0), 25.0 / 225);
  EXPECT_DOUBLE_EQ(table.ToLinear(5.0 / 15, 2), 3 * 25.0 / 225);
  EXPECT_FALSE(table.Saturated(13.0 / 15));
  EXPECT_TRUE(table.Saturated(14.0 / 15));
}

TEST(Response, TableErrorsNameTheField) {
  nlohmann::json j = Table(2, 3);
  j["channels"][1][2] = -5.0;
  try {
    TableResponse(JsonField(j, "r.json"), "r.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), AtField("channels[1][2]"));
    EXPECT_NE(std::string(e.what()).find("monotonic"), std::string::npos);
  }
  nlohmann::json short_table = Table(2, 3);
  short_table["channels"][0].erase(0);
  EXPECT_THROW(TableResponse(JsonField(short_table, "r.json"), "r.json"), InputError);
  nlohmann::json bad_saturation = Table(2, 4);
  EXPECT_THROW(TableResponse(JsonField(bad_saturation, "r.json"), "r.json"), InputError);
}

}  // namespace
}  // namespace lumiere
