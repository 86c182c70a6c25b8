#include "service/jobs.h"

#include <gtest/gtest.h>

#include "core/base/error.h"

namespace lumiere {
namespace {

TEST(CaptureRequest, DefaultsFromAnEmptyBody) {
  const CaptureRequest r = ParseCaptureRequest("");
  EXPECT_FALSE(r.frames.has_value());
  EXPECT_TRUE(r.bracket.empty());
  EXPECT_EQ(r.budget, 0);
  EXPECT_EQ(ParseCaptureRequest("{}").budget, 0);
}

TEST(CaptureRequest, ReadsEveryField) {
  const CaptureRequest r = ParseCaptureRequest(
      R"({"frames": 3, "exposure_us": 8000, "gain": 1.5, "bracket": [-2, 0, 2], "budget": 4})");
  EXPECT_EQ(*r.frames, 3);
  EXPECT_EQ(*r.exposure_us, 8000);
  EXPECT_EQ(*r.gain, 1.5);
  EXPECT_EQ(r.bracket, (std::vector<double>{-2, 0, 2}));
  EXPECT_EQ(r.budget, 4);
}

// Each bad body is refused with the field named.
TEST(CaptureRequest, NamesTheBadField) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"[1]", "object"},
      {"{\"frame\": 1}", "frame"},
      {"{\"frames\": -1}", "frames"},
      {"{\"frames\": 100000}", "frames"},
      {"{\"frames\": \"3\"}", "frames"},
      {"{\"exposure_us\": 0}", "exposure_us"},
      {"{\"gain\": -1}", "gain"},
      {"{\"bracket\": [0, 1]}", "bracket"},
      {"{\"exposure_us\": 10, \"bracket\": [0, 99]}", "bracket"},
      {"{\"budget\": -1}", "budget"},
      {"{\"frames\": 1", "request body"},
  };
  for (const auto& [body, field] : bad) {
    try {
      ParseCaptureRequest(body);
      ADD_FAILURE() << body << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << body << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace lumiere
