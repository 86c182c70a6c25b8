// Uncompressed camera frame layouts, as V4L2 and libcamera hand them over,
// converted to 8-bit RGB (values c / 255). The names say the byte order in
// memory, which is what matters: V4L2's RGB24 is R, G, B in memory;
// libcamera's RGB888 (a DRM fourcc, little-endian) is B, G, R in memory.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/io/image.h"

namespace lumiere {

enum class PackedLayout {
  kGrey,  // Y
  kRgb,   // R G B
  kBgr,   // B G R
  kBgrx,  // B G R X (libcamera XRGB8888)
  kYuyv,  // Y0 U Y1 V for two pixels, BT.601 limited range
};

// Bytes per pixel of a row (YUYV: 2 per pixel, 4 per pair).
int BytesPerPixel(PackedLayout layout);

// Converts `bytes` bytes of a frame with rows `stride` bytes apart (0: tight).
// Rows that the data does not hold whole (a short frame) stay black.
Image PackedToRgb(PackedLayout layout, const uint8_t* data, size_t bytes, int width, int height, int stride);

}  // namespace lumiere
