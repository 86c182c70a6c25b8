// JPEG for the service's preview: libjpeg-turbo's TurboJPEG API, in
// process (the image codecs module, core/io/image_codecs.h, is for files;
// the preview encodes every frame and decodes a camera's MJPEG to grey for
// the tag detector, each in a few milliseconds at 640 x 480).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "calib/grey_image.h"

namespace lumiere {

// 8-bit RGB pixels, row-major, 3 bytes a pixel, row 0 at the top.
struct Rgb8 {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;
};

// `image` as a baseline JPEG (4:2:0). Throws std::runtime_error on failure.
std::string EncodeJpeg(const Rgb8& image, int quality = 80);
// A JPEG's pixels as grey (the decoder's luma). Throws InputError naming
// `shown` when it is not a JPEG, or larger than kMaxImagePixels.
GreyImage DecodeJpegGrey(const std::string& jpeg, const std::string& shown);
// And as RGB.
Rgb8 DecodeJpegRgb(const std::string& jpeg, const std::string& shown);
// Normalised RGB codes (core/io/image.h, values c / 255) as 8 bits; grey
// images become RGB.
Rgb8 ToRgb8(const Image& image);
// Rec. 601 luma, as calib's ToGrey.
GreyImage GreyOf(const Rgb8& image);

}  // namespace lumiere
