#include "capture/pixel_format.h"

#include <algorithm>

namespace lumiere {

int BytesPerPixel(PackedLayout layout) {
  switch (layout) {
    case PackedLayout::kGrey:
      return 1;
    case PackedLayout::kYuyv:
      return 2;
    case PackedLayout::kRgb:
    case PackedLayout::kBgr:
      return 3;
    case PackedLayout::kBgrx:
      return 4;
  }
  return 1;
}

Image PackedToRgb(PackedLayout layout, const uint8_t* data, size_t bytes, int width, int height, int stride) {
  Image out(width, height, 3);
  if (stride <= 0) stride = width * BytesPerPixel(layout);
  auto put = [&](int x, int y, double r, double g, double b) {
    float* p = &out.pixels[(size_t(y) * width + x) * 3];
    p[0] = float(std::clamp(r, 0.0, 255.0) / 255);
    p[1] = float(std::clamp(g, 0.0, 255.0) / 255);
    p[2] = float(std::clamp(b, 0.0, 255.0) / 255);
  };
  const size_t row_bytes = size_t(width) * BytesPerPixel(layout);
  for (int y = 0; y < height; ++y) {
    if (size_t(y) * stride + row_bytes > bytes) break;  // a short frame
    const uint8_t* row = data + size_t(y) * stride;
    for (int x = 0; x < width; ++x) {
      switch (layout) {
        case PackedLayout::kGrey:
          put(x, y, row[x], row[x], row[x]);
          break;
        case PackedLayout::kRgb:
          put(x, y, row[3 * x], row[3 * x + 1], row[3 * x + 2]);
          break;
        case PackedLayout::kBgr:
          put(x, y, row[3 * x + 2], row[3 * x + 1], row[3 * x]);
          break;
        case PackedLayout::kBgrx:
          put(x, y, row[4 * x + 2], row[4 * x + 1], row[4 * x]);
          break;
        case PackedLayout::kYuyv: {
          const uint8_t* pair = row + (x / 2) * 4;
          const double Y = 1.164 * ((x % 2 ? pair[2] : pair[0]) - 16.0), U = pair[1] - 128.0,
                       V = pair[3] - 128.0;
          put(x, y, Y + 1.596 * V, Y - 0.392 * U - 0.813 * V, Y + 2.017 * U);
          break;
        }
      }
    }
  }
  return out;
}

}  // namespace lumiere
