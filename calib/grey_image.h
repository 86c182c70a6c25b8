// 8-bit grey images for the tag detector, read from any image lumiere reads.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/image.h"
#include "core/io/response.h"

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

// The same weights on values linear in radiance: each channel through
// `response`, times `scale`, clamped to [0, 1] and rounded to 8 bits. Lens
// blur and the pixels' area mix black and white in linear light, so a tag's
// edge lies where the linear value is halfway between the two; in the
// gamma-encoded codes the halfway point sits in the black, and the detector's
// quads come out small (0.2 px inward on the fixtures: docs/registration.md).
GreyImage LinearGrey(const Image& rgb, const Response& response, double scale);

}  // namespace lumiere
