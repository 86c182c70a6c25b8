// The interface between core/io/image_io.cpp and lumiere's image codec module,
// liblumiere_image_codecs.so: OpenImageIO, OpenCV's imgcodecs and libjpeg
// behind a table of functions, loaded with dlopen by the first read or write that
// needs them. Debian's OpenImageIO and imgcodecs bring about 260 shared
// libraries (GDAL, OpenVDB, FFmpeg, DCMTK...), which the dynamic loader took
// 0.6-1.2 s to map and bind at every start of `lumiere`; image_io.cpp reads
// PNG and EXR headers and writes EXR itself (OpenEXR), so `lumiere render`
// loads none of them (docs/forward.md, "The speed goal").
//
// The module and lumiere are built together (one compiler, one standard
// library), so the table passes C++ types; no exception crosses it: a
// function returns false (or null) and says why in *error.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/image.h"
#include "core/io/image_io.h"

namespace lumiere::codecs {

// The table's layout; the loader refuses a module of another version.
inline constexpr int kAbiVersion = 2;

// The module's file name, and the environment variable that may name its path.
inline constexpr const char* kModuleFile = "liblumiere_image_codecs.so";
inline constexpr const char* kModuleVariable = "LUMIERE_IMAGE_CODECS";

struct Reader;  // an open image, the module's

struct Table {
  int abi_version;
  // Opens a file (bytes null) or an encoded image held in `*bytes` (which
  // must outlive the reader; `extension` names its format). Null on failure,
  // with *error the whole message ("cannot read the image: ...").
  Reader* (*open)(const std::string& path, const std::string* bytes, const std::string& extension,
                  std::string* error);
  // The open image's header; *depth is its third dimension (1 for 2D).
  void (*header)(const Reader& reader, ImageHeader* header, int* depth);
  // Its pixels as RGB floats (image_io.h's ReadImageRgb).
  bool (*read_rgb)(Reader& reader, Image* out, std::string* error);
  void (*close)(Reader* reader);
  // Writes `image` to `temporary`, in the format that `path`'s extension
  // names (image_io.h's WriteImage). *error is the whole message.
  bool (*write_image)(const std::string& temporary, const std::string& path, const Image& image,
                      bool full_float, std::string* error);
  // Writes 16-bit codes (image_io.h's WriteImageU16).
  bool (*write_u16)(const std::string& temporary, const std::string& path, int width, int height,
                    int channels, const std::vector<uint16_t>& codes, std::string* error);
  // A JPEG's luma codes as libjpeg decodes them to grey (OpenCV's imread,
  // IMREAD_GRAYSCALE).
  bool (*read_jpeg_luma)(const std::string& path, LumaCodes* out, std::string* error);
  // A JPEG's quantisation as far as its blocks' means go (libjpeg's header).
  bool (*read_jpeg_coding)(const std::string& path, JpegCoding* out, std::string* error);
};

// The first of `candidates` that loads as the module, or a std::runtime_error
// naming the module and every path tried with the loader's reason.
const Table& LoadModule(const std::vector<std::filesystem::path>& candidates);

// Where the module is looked for: $LUMIERE_IMAGE_CODECS alone when set;
// otherwise beside the executable, then where the build put it.
std::vector<std::filesystem::path> ModuleCandidates();

}  // namespace lumiere::codecs

// The module's one exported symbol: a codecs::Table, returned as the type the
// loader calls it through (core/base/module_loader.h; another type is
// undefined behaviour, which UBSan's -fsanitize=function reported).
extern "C" const void* lumiere_image_codecs_table();
