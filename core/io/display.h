// Radiance images made viewable: a display scale and the sRGB encoding
// (IEC 61966-2-1), for the report's pictures and for detecting tags on float
// frames.
#pragma once

#include "core/io/image.h"

namespace lumiere {

// Linear [0, 1] -> sRGB-encoded [0, 1]: the inverse of SrgbResponse.
double SrgbEncode(double linear);

// The scale that maps the 99th-percentile luminance (Rec. 709 weights) of
// an RGB image to 0.9 (1 for a black image).
float DisplayScale(const Image& rgb);

// Times `scale`, clamped to [0, 1], sRGB-encoded.
Image ToDisplay(const Image& rgb, float scale);

}  // namespace lumiere
