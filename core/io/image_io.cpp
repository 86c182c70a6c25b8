#include "core/io/image_io.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <OpenEXR/ImfVersion.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>

#include "core/base/error.h"
#include "core/base/interrupt.h"
#include "core/base/module_loader.h"
#include "core/base/text_file.h"
#include "core/base/version.h"
#include "core/io/image_codecs.h"

namespace lumiere {
namespace {
// The limits of image_io.h on a header's width, height and channel count.
void CheckSize(int64_t width, int64_t height, int64_t channels, int64_t max_pixels,
               const std::string& shown) {
  // (The product in double: an EXR's sides may each reach 2^32.)
  const double pixels = double(width) * double(height);
  if (pixels > double(max_pixels)) {
    char product[32];
    std::snprintf(product, sizeof product, "%.0f", pixels);
    throw InputError(shown, "",
                     "image too large: " + std::to_string(width) + " x " + std::to_string(height) + " = " +
                         product + " pixels, the most lumiere reads is " + std::to_string(max_pixels));
  }
  if (channels > kMaxImageChannels)
    throw InputError(shown, "",
                     "image has " + std::to_string(channels) + " channels, the most lumiere reads is " +
                         std::to_string(kMaxImageChannels));
}

// The size of an OpenEXR attribute value of a fixed-size type, 0 otherwise
// (OpenEXR's ImfStandardAttributes and ImfAttribute types).
int64_t FixedExrSize(const std::string& type) {
  static const std::pair<const char*, int64_t> kSizes[] = {{"box2i", 16},      {"box2f", 16},
                                                           {"compression", 1}, {"lineOrder", 1},
                                                           {"envmap", 1},      {"deepImageState", 1},
                                                           {"int", 4},         {"float", 4},
                                                           {"double", 8},      {"rational", 8},
                                                           {"timecode", 8},    {"v2i", 8},
                                                           {"v2f", 8},         {"v2d", 16},
                                                           {"v3i", 12},        {"v3f", 12},
                                                           {"v3d", 24},        {"m33f", 36},
                                                           {"m33d", 72},       {"m44f", 64},
                                                           {"m44d", 128},      {"chromaticities", 32},
                                                           {"keycode", 28},    {"tiledesc", 9}};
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
  if (!read(0, 8, magic) || magic[0] != 0x76 || magic[1] != 0x2f || magic[2] != 0x31 || magic[3] != 0x01)
    return;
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
    return int64_t(
        int32_t(uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24));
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
        fail("attribute '" + name + "' of type " + type + " declares " + std::to_string(declared) +
             " bytes, its type takes " + std::to_string(fixed));
      if (type == "preview" &&
          !(declared >= 8 && read(at, 8, b) &&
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
          fail("attribute '" + name + "': its channel list does not fill its " + std::to_string(declared) +
               " bytes");
        if (name == "channels") channels = listed;
      }
      at += uint64_t(declared);
    }
    if (width > 0 && height > 0) CheckSize(width, height, channels, max_pixels, shown);
    if (256.0 * double(width) * double(std::max<int64_t>(channels, 1)) > double(most_samples))
      fail(std::to_string(width) + " pixels x " + std::to_string(channels) +
           " channels a row: OpenEXR's buffer of " + "256 rows would exceed " + std::to_string(most_samples) +
           " samples");
    if (double(tile_x) * double(tile_y) * double(std::max<int64_t>(channels, 1)) > double(most_samples))
      fail("tiles of " + std::to_string(tile_x) + " x " + std::to_string(tile_y) + " pixels x " +
           std::to_string(channels) + " channels exceed " + std::to_string(most_samples) + " samples");
    if (!multipart) return;
  }
}

// Bytes of a file at an offset, for the header checks (false past the end).
class FileBytes {
 public:
  FileBytes(const std::filesystem::path& path, uint64_t size) : in_(path, std::ios::binary), size_(size) {}
  bool operator()(uint64_t offset, size_t n, void* out) const {
    return offset + n <= size_ && in_.seekg(std::streamoff(offset)) &&
           in_.read(static_cast<char*>(out), std::streamsize(n));
  }
  uint64_t size() const { return size_; }

 private:
  mutable std::ifstream in_;
  uint64_t size_;
};

uint32_t BigEndian32(const unsigned char* b) {
  return uint32_t(b[0]) << 24 | uint32_t(b[1]) << 16 | uint32_t(b[2]) << 8 | uint32_t(b[3]);
}

// A PNG's header as OpenImageIO gives it, read here when that is beyond
// doubt; otherwise nullopt, and the module's OpenImageIO (libpng) decides.
// The PNG specification (3rd ed., 5.2-5.3, 11.2.1): an 8-byte signature,
// then chunks of a big-endian length, a 4-letter type, the data and the
// CRC-32 of type and data; IHDR first (width, height, bit depth, colour
// type, compression, filter and interlace methods). Read here: 8- or 16-bit
// grey (1 channel), RGB (3), grey + alpha (2) or RGBA (4), the fields as
// libpng's png_check_IHDR accepts them (sides up to its default limit of
// 10^6), every chunk up to the first IDAT whole with its CRC right, and none
// of them critical (an upper-case first letter) nor one that changes what
// libpng makes of the pixels or OpenImageIO of the bits: PLTE, tRNS (libpng
// expands both to RGB / alpha), sBIT.
std::optional<ImageHeader> PngHeader(FileBytes& read) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  unsigned char b[8];
  if (!read(0, 8, b) || std::memcmp(b, kSignature, 8) != 0) return std::nullopt;
  ImageHeader h;
  uint64_t at = 8;
  for (int chunk = 0; chunk < 64; ++chunk) {
    if (!read(at, 8, b)) return std::nullopt;
    const uint32_t length = BigEndian32(b);
    const std::string type(reinterpret_cast<const char*>(b + 4), 4);
    if (type == "IDAT") return chunk > 0 ? std::optional<ImageHeader>(h) : std::nullopt;
    if (length > (1u << 20) || (chunk == 0) != (type == "IHDR")) return std::nullopt;
    std::vector<unsigned char> data(4 + size_t(length) + 4);  // type, data, CRC
    if (!read(at + 4, data.size(), data.data())) return std::nullopt;
    if (crc32(crc32(0, nullptr, 0), data.data(), uInt(4 + length)) != BigEndian32(&data[4 + length]))
      return std::nullopt;
    if (chunk == 0) {
      const unsigned char* d = &data[4];
      const uint32_t width = BigEndian32(d), height = BigEndian32(d + 4);
      static const int kChannels[7] = {1, 0, 3, 0, 2, 0, 4};  // by colour type
      if (length != 13 || width < 1 || width > 1000000 || height < 1 || height > 1000000 ||
          (d[8] != 8 && d[8] != 16) || d[9] > 6 || kChannels[d[9]] == 0 || d[10] != 0 || d[11] != 0 ||
          d[12] > 1)
        return std::nullopt;
      h.width = int(width), h.height = int(height), h.channels = kChannels[d[9]], h.bits = d[8];
      h.is_float = false;
      h.format = "png";
    } else if (std::isupper(static_cast<unsigned char>(type[0])) || type == "tRNS" || type == "sBIT") {
      return std::nullopt;
    }
    at += 8 + uint64_t(length) + 4;
  }
  return std::nullopt;
}

// An OpenEXR file's header as OpenImageIO gives it, read here with OpenEXR
// itself (after CheckExrHeader) for a single-part image file whose channels
// are all half or all float, none subsampled; otherwise nullopt, and the
// module's OpenImageIO decides.
std::optional<ImageHeader> ExrHeader(const std::filesystem::path& path, FileBytes& read) {
  unsigned char b[8];
  if (!read(0, 8, b) || !Imf::isImfMagic(reinterpret_cast<const char*>(b))) return std::nullopt;
  const int version = int(uint32_t(b[4]) | uint32_t(b[5]) << 8 | uint32_t(b[6]) << 16 | uint32_t(b[7]) << 24);
  if (Imf::isMultiPart(version) || Imf::isNonImage(version)) return std::nullopt;
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& header = file.header();
    std::optional<Imf::PixelType> type;
    int channels = 0;
    for (auto c = header.channels().begin(); c != header.channels().end(); ++c, ++channels) {
      const Imf::Channel& channel = c.channel();
      if ((type && *type != channel.type) || channel.xSampling != 1 || channel.ySampling != 1)
        return std::nullopt;
      type = channel.type;
    }
    if (!type || (*type != Imf::HALF && *type != Imf::FLOAT)) return std::nullopt;
    const Imath::Box2i window = header.dataWindow();
    ImageHeader h;
    h.width = window.max.x - window.min.x + 1;
    h.height = window.max.y - window.min.y + 1;
    if (h.width <= 0 || h.height <= 0) return std::nullopt;
    h.channels = channels;
    h.is_float = true;
    h.bits = *type == Imf::HALF ? 16 : 32;
    h.format = "openexr";
    return h;
  } catch (const std::exception&) {
    return std::nullopt;  // the module's OpenImageIO says why
  }
}

void CheckLimit(int64_t max_pixels) {
  if (max_pixels > kMaxImagePixels) throw std::invalid_argument("max_pixels over kMaxImagePixels");
}

std::string Lowercase(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

const codecs::Table& Codecs() {
  static const codecs::Table& table = codecs::LoadModule(codecs::ModuleCandidates());
  return table;
}

// An image open in the module, its header checked against the limits of
// image_io.h (a 2D image with at least one channel), before any pixel is
// read or allocated; or an InputError naming `shown`.
class Opened {
 public:
  Opened(const std::string& path, const std::string* bytes, const std::string& extension,
         const std::string& shown, int64_t max_pixels)
      : codecs_(Codecs()) {
    std::string error;
    reader_ = codecs_.open(path, bytes, extension, &error);
    if (!reader_) throw InputError(shown, "", error);
    int depth = 1;
    codecs_.header(*reader_, &header_, &depth);
    if (header_.width <= 0 || header_.height <= 0 || header_.channels <= 0 || depth > 1) {
      codecs_.close(reader_);
      throw InputError(shown, "", "not a 2D image with at least one channel");
    }
    try {
      CheckSize(header_.width, header_.height, header_.channels, max_pixels, shown);
    } catch (...) {
      codecs_.close(reader_);
      throw;
    }
  }
  ~Opened() { codecs_.close(reader_); }
  Opened(const Opened&) = delete;
  Opened& operator=(const Opened&) = delete;

  const ImageHeader& header() const { return header_; }

  Image ReadRgb(const std::string& shown, ImageHeader* header) {
    if (header) *header = header_;
    Image out;
    std::string error;
    if (!codecs_.read_rgb(*reader_, &out, &error)) throw InputError(shown, "", error);
    return out;
  }

 private:
  const codecs::Table& codecs_;
  codecs::Reader* reader_ = nullptr;
  ImageHeader header_;
};

// The file's EXR header checked (CheckExrHeader), then opened in the module.
std::unique_ptr<Opened> OpenFile(const std::filesystem::path& path, const std::string& shown,
                                 int64_t max_pixels, std::optional<ImageHeader>* native = nullptr) {
  CheckLimit(max_pixels);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(shown, "", "image file not found");
  CheckRegularFile(path, shown);
  const uint64_t size = std::filesystem::file_size(path, ec);
  if (!ec) {
    FileBytes read(path, size);
    CheckExrHeader(size, read, max_pixels, shown);
    if (native) {
      *native = PngHeader(read);
      if (!*native) *native = ExrHeader(path, read);
      if (*native) {
        CheckSize((*native)->width, (*native)->height, (*native)->channels, max_pixels, shown);
        return nullptr;
      }
    }
  }
  return std::make_unique<Opened>(path.string(), nullptr, "", shown, max_pixels);
}

}  // namespace

ImageHeader ReadImageHeader(const std::filesystem::path& path, const std::string& shown, int64_t max_pixels) {
  std::optional<ImageHeader> native;
  const auto opened = OpenFile(path, shown, max_pixels, &native);
  return opened ? opened->header() : *native;
}

Image ReadImageRgb(const std::filesystem::path& path, const std::string& shown, ImageHeader* header,
                   int64_t max_pixels) {
  return OpenFile(path, shown, max_pixels)->ReadRgb(shown, header);
}

Image DecodeImageRgb(const std::string& bytes, const std::string& extension, const std::string& shown,
                     ImageHeader* header, int64_t max_pixels) {
  CheckLimit(max_pixels);
  CheckExrHeader(
      bytes.size(),
      [&](uint64_t offset, size_t n, void* out) {
        if (offset + n > bytes.size()) return false;
        std::memcpy(out, bytes.data() + offset, n);
        return true;
      },
      max_pixels, shown);
  return Opened("", &bytes, extension, shown, max_pixels).ReadRgb(shown, header);
}

LumaCodes ReadJpegLuma(const std::filesystem::path& path, const std::string& shown) {
  CheckRegularFile(path, shown);
  LumaCodes out;
  std::string error;
  if (!Codecs().read_jpeg_luma(path.string(), &out, &error)) throw InputError(shown, "", error);
  return out;
}

JpegCoding ReadJpegCoding(const std::filesystem::path& path, const std::string& shown) {
  CheckRegularFile(path, shown);
  JpegCoding out;
  std::string error;
  if (!Codecs().read_jpeg_coding(path.string(), &out, &error)) throw InputError(shown, "", error);
  return out;
}

void LoadImageCodecs() { Codecs(); }

namespace {

// Calls write(temporary) on a temporary file beside `path`, then renames it
// into place; the temporary file is removed if either fails.
void WriteAtomically(const std::filesystem::path& path,
                     const std::function<void(const std::string&)>& write) {
  // ".NAME.tmp.PID.EXT": hidden, and the extension still names the format.
  std::string name = ".";
  name.append(path.filename().string()).append(".tmp.").append(std::to_string(::getpid()));
  name.append(path.extension().string());
  const std::string temporary = (path.parent_path() / name).string();
  const StagedPath staged(temporary);
  ThrowIfInterrupted();  // a signal stops a run of writes between files (core/base/interrupt.h)
  std::error_code ec;
  try {
    write(temporary);
  } catch (...) {
    std::filesystem::remove(temporary, ec);
    throw;
  }
  if (Interrupted()) {
    std::filesystem::remove(temporary, ec);
    throw Cancelled();
  }
  std::filesystem::rename(temporary, path, ec);
  if (ec) {
    std::filesystem::remove(temporary, ec);
    throw std::runtime_error("cannot rename into " + path.string() + ": " + ec.message());
  }
}

// An EXR written with OpenEXR as the module's OpenImageIO writes it: one
// part, scan lines, ZIP compression, half (or float) channels named as
// OpenImageIO names 1 to 4 channels (Y; R G; R G B; R G B A), the data and
// display windows the image. Float pixels become half by rounding to the
// nearest (Imath's half(float), as OpenImageIO converts).
void WriteExr(const std::string& temporary, const std::string& shown, const Image& image, bool full_float,
              const ImageMetadata& metadata) {
  static const char* const kNames[4][4] = {{"Y"}, {"R", "G"}, {"R", "G", "B"}, {"R", "G", "B", "A"}};
  try {
    Imf::Header header(image.width, image.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    header.zipCompressionLevel() = 1;  // as the PNGs (core/io/image_codecs_oiio.cpp)
    for (const auto& [name, value] : metadata) header.insert(name, Imf::StringAttribute(value));
    const Imf::PixelType type = full_float ? Imf::FLOAT : Imf::HALF;
    // OpenEXR writes a channel from a slice of its own type only.
    std::vector<Imath::half> halves;
    if (!full_float) halves.assign(image.pixels.begin(), image.pixels.end());
    const char* data = full_float ? reinterpret_cast<const char*>(image.pixels.data())
                                  : reinterpret_cast<const char*>(halves.data());
    const size_t value = full_float ? sizeof(float) : sizeof(Imath::half);
    const size_t pixel = value * image.channels;
    Imf::FrameBuffer frame;
    for (int c = 0; c < image.channels; ++c) {
      const char* name = kNames[image.channels - 1][c];
      header.channels().insert(name, Imf::Channel(type));
      frame.insert(name, Imf::Slice(type, const_cast<char*>(data + value * c), pixel, pixel * image.width));
    }
    Imf::OutputFile file(temporary.c_str(), header);
    file.setFrameBuffer(frame);
    file.writePixels(image.height);
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot write " + shown + ": " + e.what());
  }
}

}  // namespace

ImageMetadata LumiereMetadata(const std::string& quantity, const std::string& units) {
  return {{"lumiere:version", kLumiereVersion}, {"lumiere:quantity", quantity}, {"lumiere:units", units}};
}

void WriteImage(const std::filesystem::path& path, const Image& image, bool full_float,
                const ImageMetadata& metadata) {
  if (image.pixels.size() != size_t(image.width) * image.height * image.channels)
    throw std::invalid_argument("WriteImage: the image's pixels do not match its size");
  const bool exr = Lowercase(path.extension().string()) == ".exr";
  WriteAtomically(path, [&](const std::string& temporary) {
    if (exr && image.width > 0 && image.height > 0 && image.channels >= 1 && image.channels <= 4) {
      WriteExr(temporary, path.string(), image, full_float, metadata);
      return;
    }
    std::string error;
    if (!Codecs().write_image(temporary, path.string(), image, full_float, &error))
      throw std::runtime_error(error);
  });
}

void WriteImageU16(const std::filesystem::path& path, int width, int height, int channels,
                   const std::vector<uint16_t>& codes) {
  WriteAtomically(path, [&](const std::string& temporary) {
    std::string error;
    if (!Codecs().write_u16(temporary, path.string(), width, height, channels, codes, &error))
      throw std::runtime_error(error);
  });
}

namespace codecs {

const Table& LoadModule(const std::vector<std::filesystem::path>& candidates) {
  std::string tried;
  if (const void* table = LoadModuleTable(candidates, "lumiere_image_codecs_table", kAbiVersion, &tried))
    return *static_cast<const Table*>(table);
  throw std::runtime_error(std::string("cannot load lumiere's image codec module ") + kModuleFile +
                           " (OpenImageIO, OpenCV imgcodecs), which this image needs; tried:" + tried +
                           "\n(" + kModuleVariable + " may name its path)");
}

std::vector<std::filesystem::path> ModuleCandidates() {
#ifdef LUMIERE_IMAGE_CODECS_BUILD_PATH
  return lumiere::ModuleCandidates(kModuleFile, kModuleVariable, LUMIERE_IMAGE_CODECS_BUILD_PATH);
#else
  return lumiere::ModuleCandidates(kModuleFile, kModuleVariable, nullptr);
#endif
}

}  // namespace codecs
}  // namespace lumiere
