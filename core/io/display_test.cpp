#include "core/io/display.h"

#include <gtest/gtest.h>

#include "core/io/response.h"

namespace lumiere {
namespace {

TEST(Display, SrgbEncodeInvertsTheSrgbResponse) {
  const SrgbResponse srgb;
  for (double v : {0.0, 0.001, 0.0031308, 0.01, 0.2, 0.5, 0.99, 1.0})
    // The standard's two pieces meet to within about 1e-7 at the breakpoint.
    EXPECT_NEAR(srgb.ToLinear(SrgbEncode(v), 0), v, 1e-6) << v;
  EXPECT_DOUBLE_EQ(SrgbEncode(2.0), 1.0);  // clamped
}

TEST(Display, ScaleMapsThe99thPercentileTo09) {
  Image image(100, 1, 3);
  for (int x = 0; x < 100; ++x)
    for (int c = 0; c < 3; ++c) image.at(x, 0, c) = float(x);  // luminance x
  EXPECT_NEAR(DisplayScale(image), 0.9f / 99, 1e-6);
  EXPECT_EQ(DisplayScale(Image(4, 4, 3)), 1.0f);
}

}  // namespace
}  // namespace lumiere
