#include "capture/pixel_format.h"

#include <gtest/gtest.h>

namespace lumiere {
namespace {

TEST(PackedToRgb, ByteOrderOfEachLayout) {
  // One pixel of pure red (255, 0, 0) in each layout's memory order.
  const uint8_t rgb[] = {255, 0, 0}, bgr[] = {0, 0, 255}, bgrx[] = {0, 0, 255, 7};
  for (const auto& [layout, data, bytes] :
       {std::tuple{PackedLayout::kRgb, rgb, sizeof rgb}, std::tuple{PackedLayout::kBgr, bgr, sizeof bgr},
        std::tuple{PackedLayout::kBgrx, bgrx, sizeof bgrx}}) {
    const Image image = PackedToRgb(layout, data, bytes, 1, 1, 0);
    EXPECT_FLOAT_EQ(image.at(0, 0, 0), 1.f);
    EXPECT_FLOAT_EQ(image.at(0, 0, 1), 0.f);
    EXPECT_FLOAT_EQ(image.at(0, 0, 2), 0.f);
  }
}

TEST(PackedToRgb, YuyvUsesBt601LimitedRange) {
  // Y = 16 is black, Y = 235 white, with neutral chroma (128).
  const uint8_t yuyv[] = {16, 128, 235, 128};
  const Image image = PackedToRgb(PackedLayout::kYuyv, yuyv, sizeof yuyv, 2, 1, 0);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(image.at(0, 0, c), 0.0, 1e-6);
    EXPECT_NEAR(image.at(1, 0, c), 1.0, 0.002);  // 1.164 * 219 = 254.9
  }
}

TEST(PackedToRgb, StrideSkipsPaddingAndShortFramesStayBlack) {
  // Two grey rows of 2 pixels, rows 4 bytes apart; the third row is missing.
  const uint8_t grey[] = {10, 20, 99, 99, 30, 40, 99, 99};
  const Image image = PackedToRgb(PackedLayout::kGrey, grey, sizeof grey, 2, 3, 4);
  EXPECT_FLOAT_EQ(image.at(1, 0, 0), 20.f / 255);
  EXPECT_FLOAT_EQ(image.at(0, 1, 2), 30.f / 255);
  EXPECT_FLOAT_EQ(image.at(1, 2, 0), 0.f);
}

}  // namespace
}  // namespace lumiere
