#include "core/image_io.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "core/error.h"

namespace lumiere {
namespace {

ImageHeader HeaderOf(const OIIO::ImageInput& input, const OIIO::ImageSpec& spec) {
  ImageHeader h;
  h.width = spec.width;
  h.height = spec.height;
  h.channels = spec.nchannels;
  h.is_float = spec.format.is_floating_point();
  h.bits = spec.get_int_attribute("oiio:BitsPerSample", int(spec.format.size()) * 8);
  h.format = input.format_name();
  return h;
}

// The limits of image_io.h on a header's width, height and channel count.
void CheckSize(int64_t width, int64_t height, int64_t channels, int64_t max_pixels, const std::string& shown) {
  // (The product in double: an EXR's sides may each reach 2^32.)
  const double pixels = double(width) * double(height);
  if (pixels > double(max_pixels)) {
    char product[32];
    std::snprintf(product, sizeof product, "%.0f", pixels);
    throw InputError(shown, "", "image too large: " + std::to_string(width) + " x " + std::to_string(height) + " = " +
                                    product + " pixels, the most lumiere reads is " + std::to_string(max_pixels));
  }
  if (channels > kMaxImageChannels)
    throw InputError(shown, "", "image has " + std::to_string(channels) + " channels, the most lumiere reads is " +
                                    std::to_string(kMaxImageChannels));
}

// A 2D image within the limits (image_io.h), or an InputError naming `shown`;
// checked on the header, before any pixel is read or allocated.
std::unique_ptr<OIIO::ImageInput> Checked(std::unique_ptr<OIIO::ImageInput> input, const std::string& shown,
                                          int64_t max_pixels) {
  if (!input) {
    std::string why = OIIO::geterror();
    if (why.empty()) why = "unknown format";
    throw InputError(shown, "", "cannot read the image: " + why);
  }
  if (max_pixels > kMaxImagePixels) throw std::invalid_argument("max_pixels over kMaxImagePixels");
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
    throw InputError(shown, "", "not a 2D image with at least one channel");
  CheckSize(spec.width, spec.height, spec.nchannels, max_pixels, shown);
  return input;
}

// The size of an OpenEXR attribute value of a fixed-size type, 0 otherwise
// (OpenEXR's ImfStandardAttributes and ImfAttribute types).
int64_t FixedExrSize(const std::string& type) {
  static const std::pair<const char*, int64_t> kSizes[] = {
      {"box2i", 16}, {"box2f", 16}, {"compression", 1}, {"lineOrder", 1}, {"envmap", 1}, {"deepImageState", 1},
      {"int", 4},    {"float", 4},  {"double", 8},      {"rational", 8},  {"timecode", 8}, {"v2i", 8},
      {"v2f", 8},    {"v2d", 16},   {"v3i", 12},        {"v3f", 12},      {"v3d", 24},     {"m33f", 36},
      {"m33d", 72},  {"m44f", 64},  {"m44d", 128},      {"chromaticities", 32}, {"keycode", 28}, {"tiledesc", 9}};
  for (const auto& [name, size] : kSizes)
    if (type == name) return size;
  return 0;
}

// An OpenEXR header (openexr.com, "OpenEXR File Layout": magic 76 2f 31 01,
// 4 bytes of version and flags, then per attribute a name and a type, each
// null-terminated, a little-endian int32 size and the value; a null byte
// ends a header, and a multi-part file's list of headers ends with another)
// checked before OpenEXR sees it, or an InputError. OpenEXR allocates, while
// the file is opened and so before Checked can look at the size, each
// attribute's declared size, and decompression buffers of up to 256 rows
// (DWAB) of the data window's width and all channels, or of one tile: a few
// damaged bytes could ask for gigabytes. So every attribute must fit in the
// file's `size` bytes, each part's data window and channels must pass
// CheckSize, and 256 rows (or a tile) may hold at most 4 x max_pixels
// samples (those of an RGBA image at the pixel limit). `read(offset, n,
// out)` gives n bytes at offset (false past the end). Other formats pass.
template <typename Read>
void CheckExrHeader(uint64_t size, const Read& read, int64_t max_pixels, const std::string& shown) {
  unsigned char magic[8];
  if (!read(0, 8, magic) || magic[0] != 0x76 || magic[1] != 0x2f || magic[2] != 0x31 || magic[3] != 0x01) return;
  const bool multipart = magic[5] & 0x10;  // flag bit 12
  uint64_t at = 8;
  auto fail = [&](const std::string& what) { throw InputError(shown, "", "EXR header: " + what); };
  auto text = [&](const char* what) {  // a null-terminated string at `at`, at most 255 characters
    std::string out;
    for (char c; out.size() <= 255; out.push_back(c)) {
      if (!read(at, 1, &c)) fail(std::string("the file ends inside an attribute's ") + what);
      ++at;
      if (c == 0) return out;
    }
    fail(std::string("an attribute's ") + what + " is longer than 255 characters");
    return out;
  };
  auto int32 = [](const unsigned char* b) {
    return int64_t(int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24));
  };
  const int64_t most_samples = 4 * max_pixels;
  for (int part = 0;; ++part) {
    std::string name = text("name");
    if (name.empty()) {
      if (!multipart || part > 0) return;  // the end of the (last) header
      fail("a multi-part file with no part");
    }
    int64_t width = 0, height = 0, channels = 0, tile_x = 0, tile_y = 0;
    for (; !name.empty(); name = text("name")) {
      const std::string type = text("type");
      unsigned char b[16];
      if (!read(at, 4, b)) fail("the file ends inside attribute '" + name + "'");
      const int64_t declared = int32(b);
      at += 4;
      if (declared < 0 || uint64_t(declared) > size - at)
        fail("attribute '" + name + "' declares " + std::to_string(declared) + " bytes, but the file has " +
             std::to_string(size - at) + " left");
      // OpenEXR reads a value of a known type by its type, not by the
      // declared size: the two must agree, or it reads from elsewhere than
      // here (and allocates what those bytes say).
      const int64_t fixed = FixedExrSize(type);
      if (fixed > 0 && declared != fixed)
        fail("attribute '" + name + "' of type " + type + " declares " + std::to_string(declared) + " bytes, its type takes " +
             std::to_string(fixed));
      if (type == "preview" && !(declared >= 8 && read(at, 8, b) &&
                                 8 + 4.0 * double(uint32_t(int32(b))) * double(uint32_t(int32(b + 4))) == double(declared)))
        fail("attribute '" + name + "': a preview whose size is not 8 + 4 x its width x its height bytes");
      if (type == "stringvector")  // strings of an int32 length each, filling the value
        for (uint64_t c = at, end = at + uint64_t(declared); c < end;) {
          if (end - c < 4 || !read(c, 4, b) || int32(b) < 0 || uint64_t(int32(b)) > end - c - 4)
            fail("attribute '" + name + "': a string runs past its value");
          c += 4 + uint64_t(int32(b));
        }
      if (name == "dataWindow" && type == "box2i" && read(at, 16, b)) {
        width = int32(b + 8) - int32(b) + 1, height = int32(b + 12) - int32(b + 4) + 1;
      } else if (name == "tiles" && type == "tiledesc" && read(at, 8, b)) {
        tile_x = int64_t(uint32_t(int32(b))), tile_y = int64_t(uint32_t(int32(b + 4)));
      }
      if (type == "chlist") {
        // Per channel: its name (null-terminated), then 16 bytes; a null
        // byte, the value's last, ends the list.
        const uint64_t end = at + uint64_t(declared);
        uint64_t c = at;
        int64_t listed = 0;
        for (char k; c < end && read(c, 1, &k) && k != 0; ++listed) {
          while (c < end && read(c, 1, &k) && k != 0) ++c;
          c += 1 + 16;
        }
        if (c + 1 != end)
          fail("attribute '" + name + "': its channel list does not fill its " + std::to_string(declared) + " bytes");
        if (name == "channels") channels = listed;
      }
      at += uint64_t(declared);
    }
    if (width > 0 && height > 0) CheckSize(width, height, channels, max_pixels, shown);
    if (256.0 * double(width) * double(std::max<int64_t>(channels, 1)) > double(most_samples))
      fail(std::to_string(width) + " pixels x " + std::to_string(channels) + " channels a row: OpenEXR's buffer of " +
           "256 rows would exceed " + std::to_string(most_samples) + " samples");
    if (double(tile_x) * double(tile_y) * double(std::max<int64_t>(channels, 1)) > double(most_samples))
      fail("tiles of " + std::to_string(tile_x) + " x " + std::to_string(tile_y) + " pixels x " +
           std::to_string(channels) + " channels exceed " + std::to_string(most_samples) + " samples");
    if (!multipart) return;
  }
}

std::unique_ptr<OIIO::ImageInput> Open(const std::filesystem::path& path, const std::string& shown,
                                       int64_t max_pixels) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(shown, "", "image file not found");
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (!ec) {
    std::ifstream in(path, std::ios::binary);
    CheckExrHeader(size, [&](uint64_t offset, size_t n, void* out) {
      return offset + n <= size && in.seekg(std::streamoff(offset)) && in.read(static_cast<char*>(out), std::streamsize(n));
    }, max_pixels, shown);
  }
  return Checked(OIIO::ImageInput::open(path.string()), shown, max_pixels);
}

// The pixels of an open image as RGB floats (see ReadImageRgb).
Image ReadRgb(OIIO::ImageInput& input, const std::string& shown, ImageHeader* header) {
  const OIIO::ImageSpec& spec = input.spec();
  const ImageHeader h = HeaderOf(input, spec);
  if (header) *header = h;
  // OIIO converts integer pixels to float as c / (2^bits_of_type - 1). For a
  // PNG of fewer than 8 bits OIIO has already rescaled codes to the full
  // 8-bit range, so c / 255 there equals c / (2^B - 1) as well.
  Image out(spec.width, spec.height, 3);
  auto fail = [&] { throw InputError(shown, "", "cannot decode the image: " + input.geterror()); };
  const int colour = spec.nchannels >= 3 ? 3 : 1;  // RGB (+ alpha ...), or grey (+ alpha): replicated
  if (!spec.channelformats.empty() || spec.tile_width > 0) {
    // Channels of different types, or tiles (EXR): OIIO converts the whole image.
    std::vector<float> raw(size_t(spec.width) * spec.height * colour);
    if (!input.read_image(0, 0, 0, colour, OIIO::TypeDesc::FLOAT, raw.data())) fail();
    for (size_t i = 0, n = size_t(spec.width) * spec.height; i < n; ++i)
      for (int c = 0; c < 3; ++c) out.pixels[i * 3 + c] = raw[i * colour + (colour == 3 ? c : 0)];
    return out;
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
      fail();
    float* dst = &out.pixels[size_t(y0) * spec.width * 3];
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) dst[i * 3 + c] = raw[i * spec.nchannels + (colour == 3 ? c : 0)];
  }
  return out;
}

}  // namespace

ImageHeader ReadImageHeader(const std::filesystem::path& path, const std::string& shown, int64_t max_pixels) {
  auto input = Open(path, shown, max_pixels);
  return HeaderOf(*input, input->spec());
}

Image ReadImageRgb(const std::filesystem::path& path, const std::string& shown, ImageHeader* header,
                   int64_t max_pixels) {
  auto input = Open(path, shown, max_pixels);
  return ReadRgb(*input, shown, header);
}

Image DecodeImageRgb(const std::string& bytes, const std::string& extension, const std::string& shown,
                     ImageHeader* header, int64_t max_pixels) {
  CheckExrHeader(bytes.size(), [&](uint64_t offset, size_t n, void* out) {
    if (offset + n > bytes.size()) return false;
    std::memcpy(out, bytes.data() + offset, n);
    return true;
  }, max_pixels, shown);
  OIIO::Filesystem::IOMemReader memory(bytes.data(), bytes.size());
  // The name only tells OIIO the format; the bytes come from `memory`.
  std::string name = "memory";
  name += extension;
  auto input = OIIO::ImageInput::create(name, false, nullptr, &memory);
  if (input && !input->supports("ioproxy"))
    throw InputError(shown, "", "OpenImageIO cannot decode " + extension + " from memory");
  OIIO::ImageSpec spec;
  if (!input || !input->set_ioproxy(&memory) || !input->open(name, spec)) {
    std::string why = input ? input->geterror() : OIIO::geterror();
    throw InputError(shown, "", "cannot read the image: " + (why.empty() ? std::string("unknown format") : why));
  }
  input = Checked(std::move(input), shown, max_pixels);
  return ReadRgb(*input, shown, header);
}

namespace {

// Writes through a temporary file beside `path`, then renames it into place.
void WriteAtomically(const std::filesystem::path& path, const OIIO::ImageSpec& spec, OIIO::TypeDesc data_type,
                     const void* data) {
  // ".NAME.tmp.PID.EXT": hidden, and the extension still names the format.
  std::string name = ".";
  name.append(path.filename().string()).append(".tmp.").append(std::to_string(::getpid()));
  name.append(path.extension().string());
  const std::string temporary = (path.parent_path() / name).string();
  auto out = OIIO::ImageOutput::create(temporary);
  if (!out) throw std::runtime_error("no image writer for " + path.string() + ": " + OIIO::geterror());
  if (!out->open(temporary, spec) || !out->write_image(data_type, data) || !out->close()) {
    std::error_code ec;
    std::filesystem::remove(temporary, ec);
    throw std::runtime_error("cannot write " + path.string() + ": " + out->geterror());
  }
  std::error_code ec;
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary, ec);
    throw std::runtime_error("cannot rename into " + path.string() + ": " + ec.message());
  }
}

}  // namespace

void WriteImage(const std::filesystem::path& path, const Image& image, bool full_float) {
  auto probe = OIIO::ImageOutput::create(path.string());
  if (!probe) throw std::runtime_error("no image writer for " + path.string() + ": " + OIIO::geterror());
  const bool exr = probe->format_name() == std::string("openexr");
  const OIIO::TypeDesc type = exr ? (full_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF) : OIIO::TypeDesc::UINT8;
  OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
  if (exr) spec.attribute("compression", "zip");
  WriteAtomically(path, spec, OIIO::TypeDesc::FLOAT, image.pixels.data());
}

void WriteImageU16(const std::filesystem::path& path, int width, int height, int channels,
                   const std::vector<uint16_t>& codes) {
  OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT16);
  WriteAtomically(path, spec, OIIO::TypeDesc::UINT16, codes.data());
}

}  // namespace lumiere
