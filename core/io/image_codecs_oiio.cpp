// liblumiere_image_codecs.so: image_codecs.h's table over OpenImageIO (every
// format it reads and writes), OpenCV's imgcodecs (a JPEG's luma) and
// libjpeg (a JPEG's quantisation tables). Loaded
// by core/io/image_io.cpp, which checks what it opens (the EXR header before,
// the size after) as image_io.h says.
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <jpeglib.h>

#include <algorithm>
#include <csetjmp>
#include <cstdio>
#include <exception>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "core/io/image_codecs.h"

namespace lumiere::codecs {

struct Reader {
  std::unique_ptr<OIIO::Filesystem::IOMemReader> memory;  // the encoded bytes, for an image from memory
  std::unique_ptr<OIIO::ImageInput> input;
};

namespace {

std::string OrUnknown(std::string why) { return why.empty() ? std::string("unknown format") : why; }

Reader* Open(const std::string& path, const std::string* bytes, const std::string& extension,
             std::string* error) {
  try {
    auto reader = std::make_unique<Reader>();
    if (!bytes) {
      reader->input = OIIO::ImageInput::open(path);
      if (!reader->input) {
        *error = "cannot read the image: " + OrUnknown(OIIO::geterror());
        return nullptr;
      }
      return reader.release();
    }
    reader->memory = std::make_unique<OIIO::Filesystem::IOMemReader>(bytes->data(), bytes->size());
    // The name only tells OIIO the format; the bytes come from `memory`.
    const std::string name = "memory" + extension;
    reader->input = OIIO::ImageInput::create(name, false, nullptr, reader->memory.get());
    if (reader->input && !reader->input->supports("ioproxy")) {
      *error = "OpenImageIO cannot decode " + extension + " from memory";
      return nullptr;
    }
    OIIO::ImageSpec spec;
    if (!reader->input || !reader->input->set_ioproxy(reader->memory.get()) ||
        !reader->input->open(name, spec)) {
      *error =
          "cannot read the image: " + OrUnknown(reader->input ? reader->input->geterror() : OIIO::geterror());
      return nullptr;
    }
    return reader.release();
  } catch (const std::exception& e) {
    *error = std::string("cannot read the image: ") + e.what();
    return nullptr;
  }
}

void Header(const Reader& reader, ImageHeader* h, int* depth) {
  const OIIO::ImageSpec& spec = reader.input->spec();
  h->width = spec.width;
  h->height = spec.height;
  h->channels = spec.nchannels;
  h->is_float = spec.format.is_floating_point();
  h->bits = spec.get_int_attribute("oiio:BitsPerSample", int(spec.format.size()) * 8);
  h->format = reader.input->format_name();
  *depth = spec.depth;
}

// The pixels of an open image as RGB floats (see ReadImageRgb).
bool ReadRgb(Reader& reader, Image* result, std::string* error) try {
  OIIO::ImageInput& input = *reader.input;
  const OIIO::ImageSpec& spec = input.spec();
  // OIIO converts integer pixels to float as c / (2^bits_of_type - 1). For a
  // PNG of fewer than 8 bits OIIO has already rescaled codes to the full
  // 8-bit range, so c / 255 there equals c / (2^B - 1) as well.
  Image out(spec.width, spec.height, 3);
  auto fail = [&] {
    *error = "cannot decode the image: " + input.geterror();
    return false;
  };
  const int colour = spec.nchannels >= 3 ? 3 : 1;  // RGB (+ alpha ...), or grey (+ alpha): replicated
  if (!spec.channelformats.empty() || spec.tile_width > 0) {
    // Channels of different types, or tiles (EXR): OIIO converts the whole image.
    std::vector<float> raw(size_t(spec.width) * spec.height * colour);
    if (!input.read_image(0, 0, 0, colour, OIIO::TypeDesc::FLOAT, raw.data())) return fail();
    for (size_t i = 0, n = size_t(spec.width) * spec.height; i < n; ++i)
      for (int c = 0; c < 3; ++c) out.pixels[i * 3 + c] = raw[i * colour + (colour == 3 ? c : 0)];
    *result = std::move(out);
    return true;
  }
  // Otherwise strips of rows in the file's own type and all its channels,
  // converted here (OIIO's convert_pixel_values: the same c / (2^bits - 1)).
  // OIIO 2.4's read_scanlines allocates a 64 MB buffer on every call whatever
  // the image's size (a quarter of a second each under AddressSanitizer);
  // read_native_scanlines into a strip (at most as large as the result,
  // reused) avoids that and a second whole-image copy.
  const int strip = std::min(32, spec.height);
  const size_t strip_values = size_t(spec.width) * strip * spec.nchannels;
  std::vector<unsigned char> native(strip_values * spec.format.size());
  std::vector<float> raw(strip_values);
  for (int y0 = 0; y0 < spec.height; y0 += strip) {
    const int y1 = std::min(spec.height, y0 + strip);
    const size_t n = size_t(spec.width) * (y1 - y0);
    if (!input.read_native_scanlines(0, 0, spec.y + y0, spec.y + y1, 0, native.data()) ||
        !OIIO::convert_pixel_values(spec.format, native.data(), OIIO::TypeDesc::FLOAT, raw.data(),
                                    int(n * spec.nchannels)))
      return fail();
    float* dst = &out.pixels[size_t(y0) * spec.width * 3];
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) dst[i * 3 + c] = raw[i * spec.nchannels + (colour == 3 ? c : 0)];
  }
  *result = std::move(out);
  return true;
} catch (const std::exception& e) {
  *error = std::string("cannot decode the image: ") + e.what();
  return false;
}

void Close(Reader* reader) { delete reader; }

bool Write(const std::string& temporary, const std::string& path, const OIIO::ImageSpec& spec,
           OIIO::TypeDesc data_type, const void* data, std::string* error) try {
  auto out = OIIO::ImageOutput::create(temporary);
  if (!out) {
    *error = "no image writer for " + path + ": " + OIIO::geterror();
    return false;
  }
  if (!out->open(temporary, spec) || !out->write_image(data_type, data) || !out->close()) {
    *error = "cannot write " + path + ": " + out->geterror();
    return false;
  }
  return true;
} catch (const std::exception& e) {
  *error = "cannot write " + path + ": " + e.what();
  return false;
}

bool WriteImage(const std::string& temporary, const std::string& path, const Image& image, bool full_float,
                std::string* error) try {
  auto probe = OIIO::ImageOutput::create(path);
  if (!probe) {
    *error = "no image writer for " + path + ": " + OIIO::geterror();
    return false;
  }
  const bool exr = probe->format_name() == std::string("openexr");
  const OIIO::TypeDesc type =
      exr ? (full_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF) : OIIO::TypeDesc::UINT8;
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  if (exr) spec.attribute("compression", "zip");
  // Deflate's level 1, not 6: recover's pictures in about half the time, the
  // files larger, the pixels the same (docs/notes/measurements.md, 2026-12-24).
  if (!exr) spec.attribute("png:compressionLevel", 1);
  return Write(temporary, path, spec, OIIO::TypeDesc::FLOAT, image.pixels.data(), error);
} catch (const std::exception& e) {
  *error = "cannot write " + path + ": " + e.what();
  return false;
}

bool WriteU16(const std::string& temporary, const std::string& path, int width, int height, int channels,
              const std::vector<uint16_t>& codes, std::string* error) {
  const OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT16);
  return Write(temporary, path, spec, OIIO::TypeDesc::UINT16, codes.data(), error);
}

bool ReadJpegLuma(const std::string& path, LumaCodes* out, std::string* error) try {
  // libjpeg's grayscale output is the Y channel itself.
  const cv::Mat grey = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (grey.empty() || grey.type() != CV_8UC1) {
    *error = "cannot decode the JPEG";
    return false;
  }
  out->width = grey.cols;
  out->height = grey.rows;
  out->codes.resize(size_t(out->width) * out->height);
  for (int y = 0; y < out->height; ++y)
    std::copy_n(grey.ptr<uint8_t>(y), out->width, &out->codes[size_t(y) * out->width]);
  return true;
} catch (const std::exception& e) {
  *error = std::string("cannot decode the JPEG: ") + e.what();
  return false;
}

// libjpeg reports a fatal error through error_exit, which by default ends
// the process: here it jumps back to ReadJpegCoding with the message; its
// warnings (a truncated file's) are not printed.
struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf back;
  char message[JMSG_LENGTH_MAX];
};

void JumpBack(j_common_ptr info) {
  JpegError* error = reinterpret_cast<JpegError*>(info->err);
  (*info->err->format_message)(info, error->message);
  std::longjmp(error->back, 1);
}

void Quiet(j_common_ptr) {}

// The header's tables, for JpegCoding; false (with why) where one is missing.
bool CodingOf(const jpeg_decompress_struct& info, JpegCoding* out, std::string* error) {
  using Colour = JpegCoding::Colour;
  out->colour = info.jpeg_color_space == JCS_GRAYSCALE ? Colour::kGrey
                : info.jpeg_color_space == JCS_YCbCr   ? Colour::kYCbCr
                : info.jpeg_color_space == JCS_RGB     ? Colour::kRgb
                                                       : Colour::kOther;
  out->components = std::min(info.num_components, 3);
  for (int c = 0; c < out->components; ++c) {
    const int table = info.comp_info[c].quant_tbl_no;
    const JQUANT_TBL* q = table >= 0 && table < NUM_QUANT_TBLS ? info.quant_tbl_ptrs[table] : nullptr;
    if (!q || q->quantval[0] == 0) {
      *error = "not a JPEG that libjpeg reads: component " + std::to_string(c) + " has no quantisation table";
      return false;
    }
    out->dc_step[c] = int(q->quantval[0]);
  }
  return true;
}

bool ReadJpegCoding(const std::string& path, JpegCoding* out, std::string* error) try {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) {
    *error = "cannot open the file";
    return false;
  }
  jpeg_decompress_struct info;
  JpegError jpeg_error;
  info.err = jpeg_std_error(&jpeg_error.manager);
  jpeg_error.manager.error_exit = JumpBack;
  jpeg_error.manager.output_message = Quiet;
  if (setjmp(jpeg_error.back)) {
    *error = std::string("not a JPEG that libjpeg reads: ") + jpeg_error.message;
    jpeg_destroy_decompress(&info);
    std::fclose(file);
    return false;
  }
  jpeg_create_decompress(&info);
  jpeg_stdio_src(&info, file);
  jpeg_read_header(&info, TRUE);
  const bool read = CodingOf(info, out, error);
  jpeg_destroy_decompress(&info);
  std::fclose(file);
  return read;
} catch (const std::exception& e) {
  *error = std::string("cannot read the JPEG's tables: ") + e.what();
  return false;
}

constexpr Table kTable = {kAbiVersion, Open,     Header,       ReadRgb,       Close,
                          WriteImage,  WriteU16, ReadJpegLuma, ReadJpegCoding};

}  // namespace
}  // namespace lumiere::codecs

extern "C" __attribute__((visibility("default"))) const void* lumiere_image_codecs_table() {
  return &lumiere::codecs::kTable;
}
