// Floating-point images, interleaved channels, row 0 at the top.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace lumiere {

struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<float> pixels;  // width * height * channels

  Image() = default;
  Image(int w, int h, int c, float fill = 0.f)
      : width(w), height(h), channels(c), pixels(size_t(w) * h * c, fill) {}

  float& at(int x, int y, int c) { return pixels[(size_t(y) * width + x) * channels + c]; }
  float at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels + c]; }
};

// What a file's header says, before any pixel is read.
struct ImageHeader {
  int width = 0;
  int height = 0;
  int channels = 0;
  int bits = 0;           // bits per channel: 8, 16 (integer or half), 32
  bool is_float = false;  // EXR / half / float pixels
  std::string format;     // "png", "jpeg", "openexr", ...
};

}  // namespace lumiere
