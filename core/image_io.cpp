#include "core/image_io.h"

#include <algorithm>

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

// A 2D image of sane size, or an InputError naming `shown`.
std::unique_ptr<OIIO::ImageInput> Checked(std::unique_ptr<OIIO::ImageInput> input, const std::string& shown) {
  if (!input) {
    std::string why = OIIO::geterror();
    if (why.empty()) why = "unknown format";
    throw InputError(shown, "", "cannot read the image: " + why);
  }
  const OIIO::ImageSpec& spec = input->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth > 1)
    throw InputError(shown, "", "not a 2D image with at least one channel");
  if (int64_t(spec.width) * spec.height > (int64_t(1) << 28))
    throw InputError(shown, "", "image too large (" + std::to_string(spec.width) + "x" +
                                    std::to_string(spec.height) + ")");
  return input;
}

std::unique_ptr<OIIO::ImageInput> Open(const std::filesystem::path& path, const std::string& shown) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(shown, "", "image file not found");
  return Checked(OIIO::ImageInput::open(path.string()), shown);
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
  if (spec.nchannels == 3) {  // the common case: straight into the result, no copy
    if (!input.read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, out.pixels.data())) fail();
    return out;
  }
  // Otherwise in strips of rows (no second whole-image buffer: fresh memory
  // costs a page fault per 4 KiB, which dominated decoding here). Colour
  // channels: 1 (grey), 2 (grey + alpha), 4+ (RGB + alpha ...).
  const int colour = spec.nchannels >= 3 ? 3 : 1;
  const int strip = 32;
  std::vector<float> raw(size_t(spec.width) * strip * spec.nchannels);
  for (int y0 = 0; y0 < spec.height; y0 += strip) {
    const int y1 = std::min(spec.height, y0 + strip);
    if (!input.read_scanlines(0, 0, spec.y + y0, spec.y + y1, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, raw.data()))
      fail();
    float* dst = &out.pixels[size_t(y0) * spec.width * 3];
    for (size_t i = 0, n = size_t(spec.width) * (y1 - y0); i < n; ++i)
      for (int c = 0; c < 3; ++c) dst[i * 3 + c] = raw[i * spec.nchannels + (colour == 3 ? c : 0)];
  }
  return out;
}

}  // namespace

ImageHeader ReadImageHeader(const std::filesystem::path& path, const std::string& shown) {
  auto input = Open(path, shown);
  return HeaderOf(*input, input->spec());
}

Image ReadImageRgb(const std::filesystem::path& path, const std::string& shown, ImageHeader* header) {
  auto input = Open(path, shown);
  return ReadRgb(*input, shown, header);
}

Image DecodeImageRgb(const std::string& bytes, const std::string& extension, const std::string& shown,
                     ImageHeader* header) {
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
  input = Checked(std::move(input), shown);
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
