#include "service/jpeg.h"

#include <turbojpeg.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "core/base/error.h"
#include "core/io/image_io.h"

namespace lumiere {
namespace {

struct HandleCloser {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using Handle = std::unique_ptr<void, HandleCloser>;

// The header of `jpeg`, checked; returns the decompressor.
Handle OpenJpeg(const std::string& jpeg, const std::string& shown, int* width, int* height) {
  Handle handle(tjInitDecompress());
  if (!handle) throw std::runtime_error("cannot start the JPEG decoder");
  int subsampling = 0, colourspace = 0;
  auto* bytes = reinterpret_cast<const unsigned char*>(jpeg.data());
  if (jpeg.empty() ||
      tjDecompressHeader3(handle.get(), bytes, jpeg.size(), width, height, &subsampling, &colourspace) != 0)
    throw InputError(shown, "", std::string("not a JPEG (") + tjGetErrorStr2(handle.get()) + ")");
  if (*width <= 0 || *height <= 0 || int64_t(*width) * *height > kMaxImagePixels)
    throw InputError(shown, "",
                     "a JPEG of " + std::to_string(*width) + " x " + std::to_string(*height) +
                         " pixels; at most " + std::to_string(kMaxImagePixels) + " pixels are read");
  return handle;
}

template <typename Pixels>
void Decompress(const Handle& handle, const std::string& jpeg, const std::string& shown, int width,
                int height, int format, Pixels* out) {
  auto* bytes = reinterpret_cast<const unsigned char*>(jpeg.data());
  if (tjDecompress2(handle.get(), bytes, jpeg.size(), out->data(), width, 0, height, format,
                    TJFLAG_FASTDCT) != 0 &&
      tjGetErrorCode(handle.get()) == TJERR_FATAL)
    throw InputError(shown, "", std::string("a damaged JPEG (") + tjGetErrorStr2(handle.get()) + ")");
}

}  // namespace

std::string EncodeJpeg(const Rgb8& image, int quality) {
  if (image.width <= 0 || image.height <= 0 || image.pixels.size() != size_t(image.width) * image.height * 3)
    throw std::runtime_error("EncodeJpeg: an empty or inconsistent image");
  Handle handle(tjInitCompress());
  if (!handle) throw std::runtime_error("cannot start the JPEG encoder");
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  if (tjCompress2(handle.get(), image.pixels.data(), image.width, 0, image.height, TJPF_RGB, &buffer, &size,
                  TJSAMP_420, quality, TJFLAG_FASTDCT) != 0) {
    tjFree(buffer);
    throw std::runtime_error(std::string("JPEG encoding failed: ") + tjGetErrorStr2(handle.get()));
  }
  std::string jpeg(reinterpret_cast<const char*>(buffer), size);
  tjFree(buffer);
  return jpeg;
}

GreyImage DecodeJpegGrey(const std::string& jpeg, const std::string& shown) {
  GreyImage grey;
  Handle handle = OpenJpeg(jpeg, shown, &grey.width, &grey.height);
  grey.pixels.resize(size_t(grey.width) * grey.height);
  Decompress(handle, jpeg, shown, grey.width, grey.height, TJPF_GRAY, &grey.pixels);
  return grey;
}

Rgb8 DecodeJpegRgb(const std::string& jpeg, const std::string& shown) {
  Rgb8 rgb;
  Handle handle = OpenJpeg(jpeg, shown, &rgb.width, &rgb.height);
  rgb.pixels.resize(size_t(rgb.width) * rgb.height * 3);
  Decompress(handle, jpeg, shown, rgb.width, rgb.height, TJPF_RGB, &rgb.pixels);
  return rgb;
}

Rgb8 ToRgb8(const Image& image) {
  Rgb8 out;
  out.width = image.width;
  out.height = image.height;
  out.pixels.resize(size_t(image.width) * image.height * 3);
  const size_t n = size_t(image.width) * image.height;
  const int c = image.channels;
  for (size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const float v = image.pixels[i * c + std::min(k, c - 1)];
      out.pixels[i * 3 + k] = uint8_t(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
    }
  return out;
}

GreyImage GreyOf(const Rgb8& image) {
  GreyImage grey;
  grey.width = image.width;
  grey.height = image.height;
  grey.pixels.resize(size_t(image.width) * image.height);
  for (size_t i = 0; i < grey.pixels.size(); ++i) {
    const uint8_t* p = &image.pixels[i * 3];
    grey.pixels[i] = uint8_t((299 * p[0] + 587 * p[1] + 114 * p[2] + 500) / 1000);
  }
  return grey;
}

}  // namespace lumiere
