// libFuzzer target: arbitrary pixel values (any float: NaN, infinities,
// negatives, denormals) through what every recover run does to a photo's
// radiance before any fit: the unusable-pixel mask (core/io/bundle.h), the
// display scale and the report's histogram (report/report.h). After the mask
// every pixel is finite; nothing crashes or reads out of bounds.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <vector>

#include "core/io/bundle.h"
#include "core/io/display.h"
#include "report/report.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  // The first byte picks the width (1-16), the rest are float pixels (RGB).
  const int width = 1 + data[0] % 16;
  const size_t floats = (size - 1) / sizeof(float);
  const int height = int(floats / (3 * size_t(width)));
  if (height < 1) return 0;
  lumiere::RadianceImage r;
  r.radiance = lumiere::Image(width, height, 3);
  std::memcpy(r.radiance.pixels.data(), data + 1, r.radiance.pixels.size() * sizeof(float));
  const std::vector<float> original = r.radiance.pixels;
  lumiere::MaskUnusable(data[size - 1] / 255.0, &r);
  size_t flagged = 0;
  for (size_t i = 0; i < r.saturated.size(); ++i) {
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(r.radiance.pixels[i * 3 + c])) __builtin_trap();
    flagged += r.saturated[i];
  }
  if (flagged != r.non_finite + r.negative) __builtin_trap();
  (void)lumiere::DisplayScale(r.radiance);
  // The histogram reads the unmasked photo too (its own clamping).
  lumiere::Image photo(width, height, 3);
  photo.pixels = original;
  std::vector<size_t> pixels(size_t(width) * height);
  std::iota(pixels.begin(), pixels.end(), size_t(0));
  const auto h = lumiere::MakeHistogram("o", photo, r.radiance, pixels, 32);
  // No finite photo value: no histogram (empty); else 32 bins each.
  if (h.photo.size() != h.synthetic.size() || (!h.photo.empty() && h.photo.size() != 32)) __builtin_trap();
  return 0;
}
