#include "service/jpeg.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "core/base/error.h"

namespace lumiere {
namespace {

TEST(Jpeg, RoundTripKeepsThePicture) {
  Rgb8 image;
  image.width = 64;
  image.height = 48;
  image.pixels.resize(64 * 48 * 3);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) image.pixels[(y * 64 + x) * 3 + c] = uint8_t(x < 32 ? 30 : 220);
  const std::string jpeg = EncodeJpeg(image, 90);
  ASSERT_GT(jpeg.size(), 100u);
  EXPECT_EQ(uint8_t(jpeg[0]), 0xFF);
  EXPECT_EQ(uint8_t(jpeg[1]), 0xD8);
  const GreyImage grey = DecodeJpegGrey(jpeg, "test");
  ASSERT_EQ(grey.width, 64);
  ASSERT_EQ(grey.height, 48);
  EXPECT_NEAR(grey.at(8, 24), 30, 4);
  EXPECT_NEAR(grey.at(56, 24), 220, 4);
  const Rgb8 rgb = DecodeJpegRgb(jpeg, "test");
  EXPECT_NEAR(rgb.pixels[(24 * 64 + 56) * 3], 220, 4);
}

TEST(Jpeg, DamagedInputIsAnInputError) {
  EXPECT_THROW(DecodeJpegGrey("", "frame"), InputError);
  EXPECT_THROW(DecodeJpegGrey("not a jpeg at all", "frame"), InputError);
  Rgb8 image;
  image.width = 16;
  image.height = 16;
  image.pixels.assign(16 * 16 * 3, 128);
  const std::string jpeg = EncodeJpeg(image);
  EXPECT_THROW(DecodeJpegGrey(jpeg.substr(0, 20), "frame"), InputError);
}

TEST(Jpeg, GreyUsesRec601) {
  Rgb8 image;
  image.width = 1;
  image.height = 1;
  image.pixels = {255, 0, 0};
  EXPECT_EQ(GreyOf(image).pixels[0], 76);  // 0.299 x 255
}

}  // namespace
}  // namespace lumiere
