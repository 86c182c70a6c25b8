#include "calib/grey_image.h"

#include <algorithm>
#include <cmath>

#include "core/base/error.h"
#include "core/io/image_io.h"

namespace lumiere {

GreyImage ToGrey(const Image& rgb) {
  GreyImage out;
  out.width = rgb.width;
  out.height = rgb.height;
  out.pixels.resize(size_t(rgb.width) * rgb.height);
  for (size_t i = 0; i < out.pixels.size(); ++i) {
    const float* p = &rgb.pixels[i * rgb.channels];
    const float luma = rgb.channels >= 3 ? 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2] : p[0];
    out.pixels[i] = uint8_t(std::lround(std::clamp(luma, 0.0f, 1.0f) * 255.0f));
  }
  return out;
}

GreyImage LinearGrey(const Image& rgb, const Response& response, double scale) {
  GreyImage out;
  out.width = rgb.width;
  out.height = rgb.height;
  out.pixels.resize(size_t(rgb.width) * rgb.height);
  const float weights[3] = {0.299f, 0.587f, 0.114f};
  for (size_t i = 0; i < out.pixels.size(); ++i) {
    const float* p = &rgb.pixels[i * rgb.channels];
    double y = 0;
    for (int c = 0; c < 3; ++c) y += weights[c] * response.ToLinear(p[rgb.channels >= 3 ? c : 0], c);
    out.pixels[i] = uint8_t(std::lround(std::clamp(y * scale, 0.0, 1.0) * 255.0));
  }
  return out;
}

GreyImage ReadGreyImage(const std::filesystem::path& path, const std::string& shown) {
  const ImageHeader header = ReadImageHeader(path, shown);  // existence and format checks
  if (header.format == "jpeg") {
    LumaCodes luma = ReadJpegLuma(path, shown);  // libjpeg's grayscale output (core/io/image_io.h)
    GreyImage out;
    out.width = luma.width;
    out.height = luma.height;
    out.pixels = std::move(luma.codes);
    return out;
  }
  return ToGrey(ReadImageRgb(path, shown));
}

}  // namespace lumiere
