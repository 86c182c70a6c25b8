#include "capture/exposure_confirmation.h"

#include <gtest/gtest.h>

namespace lumiere {
namespace {

TEST(ExposureConfirmation, FramesCountOnceTheMetadataShowsTheChange) {
  ExposureConfirmation c(30);
  c.Expect(8000, 2.0);
  EXPECT_FALSE(c.Confirms(2000, 2.0, 4));  // still the old exposure
  EXPECT_FALSE(c.Confirms(8000, 1.0, 4));  // gain not yet applied
  EXPECT_TRUE(c.Confirms(7990, 2.02, 4));  // within a line and a gain step
  EXPECT_FALSE(c.pending());
  EXPECT_TRUE(c.Confirms(1234, 9.0, 4));  // nothing pending: every frame counts
}

TEST(ExposureConfirmation, ToleranceIsTheLargerOfRelativeAndAbsolute) {
  ExposureConfirmation c(30);
  c.Expect(1000, std::nullopt);  // 2 % is 20 us; 100 us wins
  EXPECT_TRUE(c.Confirms(1090, std::nullopt, 4));
  c.Expect(100000, std::nullopt);  // 2 % is 2000 us
  EXPECT_FALSE(c.Confirms(97000, std::nullopt, 4));
  EXPECT_TRUE(c.Confirms(98500, std::nullopt, 4));
}

TEST(ExposureConfirmation, UnreportedSettingsWaitTheFallbackFrames) {
  ExposureConfirmation c(30);
  c.Expect(5000, std::nullopt);
  for (int i = 0; i < 4; ++i) EXPECT_FALSE(c.Confirms(std::nullopt, std::nullopt, 4)) << i;
  EXPECT_TRUE(c.Confirms(std::nullopt, std::nullopt, 4));
}

TEST(ExposureConfirmation, GivesUpWhenTheCameraNeverAppliesIt) {
  ExposureConfirmation c(5);
  c.Expect(500000, std::nullopt);  // longer than the frame duration allows
  for (int i = 0; i < 5; ++i) EXPECT_FALSE(c.Confirms(33000, std::nullopt, 4));
  EXPECT_TRUE(c.GaveUp());
  EXPECT_NE(c.Describe(33000, std::nullopt).find("asked 500000 us"), std::string::npos);
  EXPECT_NE(c.Describe(33000, std::nullopt).find("reports 33000 us"), std::string::npos);
}

}  // namespace
}  // namespace lumiere
