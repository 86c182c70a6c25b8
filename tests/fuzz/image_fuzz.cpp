// libFuzzer target: lumiere's image reader (core/io/image_io.h) on arbitrary
// bytes, decoded from memory as each format a bundle's frames may have (PNG,
// JPEG, EXR: docs/bundle_format.md). Any input must give an image or an
// InputError; never a crash, a hang, a leak or undefined behaviour.
//
// The pixel limit is lowered to 2^20 here so that a header declaring a large
// image is refused at once: the reader's default (kMaxImagePixels, 2^26) is
// checked the same way but would let one input take about 1 GB, and many
// such inputs would run into libFuzzer's 2 GB -rss_limit_mb.
#include <OpenImageIO/imageio.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "core/base/error.h"
#include "core/io/image_io.h"

namespace {
constexpr int64_t kFuzzMaxPixels = int64_t(1) << 20;
}

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  OIIO::attribute("threads", 1);  // no worker pool: the same input decodes the same way every time
  OIIO::attribute("exr_threads", 0);
  lumiere::LoadImageCodecs();  // the module that decodes (core/io/image_codecs.h), its coverage counted from
                               // the start
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  for (const char* extension : {".png", ".jpg", ".exr"}) {
    try {
      lumiere::ImageHeader header;
      const lumiere::Image image = lumiere::DecodeImageRgb(bytes, extension, "fuzz", &header, kFuzzMaxPixels);
      if (image.pixels.size() != size_t(header.width) * header.height * 3) __builtin_trap();
    } catch (const lumiere::InputError&) {
    }
  }
  return 0;
}
