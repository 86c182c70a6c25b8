#include "core/io/display.h"

#include <algorithm>
#include <cmath>

namespace lumiere {

double SrgbEncode(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1 / 2.4) - 0.055;
}

float DisplayScale(const Image& rgb) {
  std::vector<float> luma;
  luma.reserve(size_t(rgb.width) * rgb.height);
  for (size_t i = 0; i + 2 < rgb.pixels.size(); i += 3)
    luma.push_back(0.2126f * rgb.pixels[i] + 0.7152f * rgb.pixels[i + 1] + 0.0722f * rgb.pixels[i + 2]);
  if (luma.empty()) return 1.0f;
  std::nth_element(luma.begin(), luma.begin() + luma.size() * 99 / 100, luma.end());
  const float p99 = luma[luma.size() * 99 / 100];
  return p99 > 0 ? 0.9f / p99 : 1.0f;
}

Image ToDisplay(const Image& rgb, float scale) {
  Image out = rgb;
  for (float& v : out.pixels) v = float(SrgbEncode(double(v) * scale));
  return out;
}

}  // namespace lumiere
