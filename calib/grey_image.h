// 8-bit grey images for the tag detector, read from any image lumiere reads.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"

namespace lumiere {

struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  // row-major, stride = width

  uint8_t at(int x, int y) const { return pixels[size_t(y) * width + x]; }
};

// Reads an image file as 8-bit grey. A JPEG is decoded to its luma (Y)
// channel directly (libjpeg through OpenCV), as libapriltag's reference
// pipeline does with its own decoder (pjpeg, whose symbols Debian's
// libapriltag does not export); the two IDCTs may differ by a code, which
// moves corners by up to 0.1 px on the peer photographs. Other files go through OpenImageIO and are
// converted with the Rec. 601 luma weights on their (non-linear) codes.
GreyImage ReadGreyImage(const std::filesystem::path& path, const std::string& shown);

// Rec. 601 luma of normalised RGB codes in [0, 1], rounded to 8 bits.
GreyImage ToGrey(const Image& rgb);

}  // namespace lumiere
