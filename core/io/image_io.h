// Image files: PNG (8/16-bit), JPEG, EXR, and whatever else OpenImageIO
// reads. Readers never crash on a bad file: they throw InputError.
// OpenImageIO (and OpenCV's imgcodecs) live in a module loaded at the first
// call that needs them (core/io/image_codecs.h); PNG and EXR headers are read
// and EXR files written without it (OpenEXR). A module that cannot be
// loaded is a std::runtime_error naming it and where it was looked for.
// They refuse, from the header and before any pixel memory is allocated, an
// image of more than `max_pixels` pixels (width x height; kMaxImagePixels by
// default, and never more) or more than kMaxImageChannels channels.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/io/image.h"

namespace lumiere {

// 2^26 = 67,108,864 pixels (a 61-megapixel 9504 x 6336 photo fits): decoded
// to RGB floats that is 805 MB, plus OpenImageIO's own buffer of the file's
// codes (up to 537 MB for 16-bit RGBA), so under 1.4 GB in all. A header
// declaring more is refused: a few bytes of a damaged or hostile file must
// not make the reader ask for gigabytes.
inline constexpr int64_t kMaxImagePixels = int64_t(1) << 26;
// RGB, alpha and a few extra layers; the reader keeps three.
inline constexpr int kMaxImageChannels = 16;

// Reads the header only. `shown` names the file in errors.
ImageHeader ReadImageHeader(const std::filesystem::path& path, const std::string& shown,
                            int64_t max_pixels = kMaxImagePixels);

// Reads the pixels as RGB floats, normalised as docs/bundle_format.md says:
// a code c of a B-bit integer image becomes c / (2^B - 1); float pixels are
// kept as they are. Grey images are replicated to RGB; alpha is dropped.
Image ReadImageRgb(const std::filesystem::path& path, const std::string& shown, ImageHeader* header = nullptr,
                   int64_t max_pixels = kMaxImagePixels);

// The same from an encoded file held in memory (a replayed frame);
// `extension` (".png", ".exr", ".jpg") names the format.
Image DecodeImageRgb(const std::string& bytes, const std::string& extension, const std::string& shown,
                     ImageHeader* header = nullptr, int64_t max_pixels = kMaxImagePixels);

// String attributes of an EXR's header (name, value): what the pixels are
// (lumiere:quantity, lumiere:units), where they came from (lumiere:version,
// lumiere:frame, lumiere:shot).
using ImageMetadata = std::vector<std::pair<std::string, std::string>>;

// lumiere:version, lumiere:quantity and lumiere:units.
ImageMetadata LumiereMetadata(const std::string& quantity, const std::string& units);

// The units of lumiere's reflectances (rd, rs) and of its radiances.
inline constexpr const char* kReflectanceUnits = "reflectance, linear, 0 to 1 (1: all light reflected)";
inline constexpr const char* kRadianceUnits =
    "radiance in the bundle's unit (that of Ke in scene.mtl; W sr^-1 m^-2 where Ke is): the frame's linear "
    "value divided by its exposure_scale (frames.json, or lumiere's estimate: materials.json, "
    "lumiere.photometric_scale)";

// Writes an image atomically (temporary file, then rename); the format
// follows the extension. Float data goes to EXR as half unless `full_float`,
// with `metadata` in its header (other formats have none); to PNG/JPEG as
// 8-bit (values clamped to [0, 1], no transfer curve applied).
void WriteImage(const std::filesystem::path& path, const Image& image, bool full_float = false,
                const ImageMetadata& metadata = {});

// Writes 16-bit integer codes (an index map) atomically; PNG or TIFF.
void WriteImageU16(const std::filesystem::path& path, int width, int height, int channels,
                   const std::vector<uint16_t>& codes);

// 8-bit codes, row-major, stride = width.
struct LumaCodes {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> codes;
};

// A JPEG's luma (Y) as libjpeg decodes it to grey (OpenCV's imread with
// IMREAD_GRAYSCALE), for the tag detector (calib/grey_image.h).
LumaCodes ReadJpegLuma(const std::filesystem::path& path, const std::string& shown);

// How a JPEG was quantised, as far as a block's mean goes: the DC step of
// each component's quantisation table. In the JPEG standard's DCT
// normalisation the DC coefficient of an 8 x 8 block is 8 times its mean, so
// a block's mean code is kept to within step / 16. `colour`: what the
// components are (grey: one, luma; YCbCr: JFIF's luma and chroma; RGB: the
// channels themselves; other: CMYK or YCCK, whose bound is not derived).
struct JpegCoding {
  enum class Colour { kGrey, kYCbCr, kRgb, kOther };
  Colour colour = Colour::kOther;
  int components = 0;
  std::array<int, 3> dc_step{0, 0, 0};
};

// A JPEG's coding (libjpeg reads its header); an InputError where it is no JPEG.
JpegCoding ReadJpegCoding(const std::filesystem::path& path, const std::string& shown);

// Loads the codec module now rather than at the first image that needs it
// (a fuzzer, so that its coverage is there from the start).
void LoadImageCodecs();

}  // namespace lumiere
