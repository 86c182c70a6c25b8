#include "core/io/image_io.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <tuple>

#include "core/base/error.h"
#include "core/io/image_codecs.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

class ImageIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lumiere_image_io_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Writes integer pixels with OIIO itself (not with lumiere's writer).
  template <typename T>
  fs::path WriteCodes(const std::string& name, int channels, const std::vector<T>& codes,
                      OIIO::TypeDesc type) {
    const fs::path path = dir_ / name;
    auto out = OIIO::ImageOutput::create(path.string());
    OIIO::ImageSpec spec(int(codes.size() / channels), 1, channels, type);
    EXPECT_TRUE(out->open(path.string(), spec));
    EXPECT_TRUE(out->write_image(type, codes.data()));
    out->close();
    return path;
  }

  fs::path dir_;
};

TEST_F(ImageIoTest, EightBitCodesAreDividedBy255) {
  const auto path = WriteCodes<uint8_t>("a.png", 3, {0, 128, 255, 1, 2, 3}, OIIO::TypeDesc::UINT8);
  ImageHeader header;
  const Image image = ReadImageRgb(path, "a.png", &header);
  EXPECT_EQ(header.bits, 8);
  EXPECT_FALSE(header.is_float);
  EXPECT_EQ(image.width, 2);
  EXPECT_FLOAT_EQ(image.at(0, 0, 1), 128.0f / 255.0f);
  EXPECT_FLOAT_EQ(image.at(0, 0, 2), 1.0f);
  EXPECT_FLOAT_EQ(image.at(1, 0, 0), 1.0f / 255.0f);
}

TEST_F(ImageIoTest, SixteenBitCodesAreDividedBy65535) {
  const auto path = WriteCodes<uint16_t>("b.png", 1, {0, 1000, 65535}, OIIO::TypeDesc::UINT16);
  ImageHeader header;
  const Image image = ReadImageRgb(path, "b.png", &header);
  EXPECT_EQ(header.bits, 16);
  EXPECT_EQ(header.channels, 1);
  // Grey is replicated to RGB.
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(image.at(1, 0, c), 1000.0f / 65535.0f);
  EXPECT_FLOAT_EQ(image.at(2, 0, 0), 1.0f);
}

TEST_F(ImageIoTest, ExrValuesAreKeptAsTheyAre) {
  const auto path = WriteCodes<float>("c.exr", 4, {12.5f, 0.001f, 3.0f, 0.5f}, OIIO::TypeDesc::FLOAT);
  ImageHeader header;
  const Image image = ReadImageRgb(path, "c.exr", &header);
  EXPECT_TRUE(header.is_float);
  EXPECT_FLOAT_EQ(image.at(0, 0, 0), 12.5f);
  EXPECT_FLOAT_EQ(image.at(0, 0, 1), 0.001f);
  EXPECT_EQ(image.channels, 3);  // alpha dropped
}

TEST_F(ImageIoTest, DecodingFromMemoryMatchesReadingTheFile) {
  const auto png = WriteCodes<uint8_t>("m.png", 3, {0, 128, 255, 1, 2, 3}, OIIO::TypeDesc::UINT8);
  const auto exr = WriteCodes<float>("m.exr", 3, {12.5f, 0.001f, 3.0f}, OIIO::TypeDesc::FLOAT);
  for (const auto& path : {png, exr}) {
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ImageHeader header;
    const Image decoded = DecodeImageRgb(bytes, path.extension().string(), "m", &header);
    EXPECT_EQ(decoded.pixels, ReadImageRgb(path, "m").pixels) << path;
    EXPECT_EQ(header.is_float, path.extension() == ".exr");
  }
  try {
    DecodeImageRgb("not a png", ".png", "frames/bad.png");
    FAIL() << "garbage decoded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frames/bad.png"), std::string::npos) << e.what();
  }
}

TEST_F(ImageIoTest, RoundTripsThroughTheAtomicWriter) {
  Image image(3, 2, 3);
  for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(i) * 0.25f;
  WriteImage(dir_ / "d.exr", image, /*full_float=*/true);
  const Image back = ReadImageRgb(dir_ / "d.exr", "d.exr");
  EXPECT_EQ(back.pixels, image.pixels);
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << "temporary file left";
}

TEST_F(ImageIoTest, BadFilesAreInputErrors) {
  EXPECT_THROW(ReadImageHeader(dir_ / "missing.png", "missing.png"), InputError);
  std::ofstream(dir_ / "junk.png") << "this is not a PNG";
  try {
    ReadImageRgb(dir_ / "junk.png", "frames/junk.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "frames/junk.png");
  }
  // A truncated PNG: a real header, then nothing.
  const auto good = WriteCodes<uint8_t>("e.png", 3, std::vector<uint8_t>(300, 7), OIIO::TypeDesc::UINT8);
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream(dir_ / "cut.png", std::ios::binary) << bytes.substr(0, 40);
  EXPECT_THROW(ReadImageRgb(dir_ / "cut.png", "cut.png"), InputError);
}

// A PNG with no pixel data: a header declaring `width` x `height` 8-bit
// RGB, as a damaged file may.
std::string PngHeaderOnly(uint32_t width, uint32_t height) {
  auto crc32 = [](const std::string& bytes) {  // PNG's CRC-32 (ISO 3309), bitwise
    uint32_t crc = 0xffffffffu;
    for (unsigned char b : bytes) {
      crc ^= b;
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return crc ^ 0xffffffffu;
  };
  auto be32 = [](uint32_t v) { return std::string{char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; };
  auto chunk = [&](const std::string& type_and_data) {
    return be32(uint32_t(type_and_data.size() - 4)) + type_and_data + be32(crc32(type_and_data));
  };
  // libpng reads the header up to the first IDAT chunk: one of 2 bytes (a zlib header, no data).
  return std::string("\x89PNG\r\n\x1a\n", 8) +
         chunk("IHDR" + be32(width) + be32(height) + std::string{8, 2, 0, 0, 0}) + chunk("IDAT\x78\x9c") +
         chunk("IEND");
}

TEST_F(ImageIoTest, ADeclaredSizeOverTheLimitIsRefusedBeforeAnyPixelIsAllocated) {
  // 100000 x 100000 RGB would ask for 120 GB of floats: refused from the
  // header (an InputError naming the file, the size and the limit), not a
  // std::bad_alloc or an out-of-memory kill.
  const std::string bytes = PngHeaderOnly(100000, 100000);
  std::ofstream(dir_ / "huge.png", std::ios::binary) << bytes;
  for (int route = 0; route < 3; ++route) {
    try {
      if (route == 0) ReadImageRgb(dir_ / "huge.png", "frames/huge.png");
      if (route == 1) ReadImageHeader(dir_ / "huge.png", "frames/huge.png");
      if (route == 2) DecodeImageRgb(bytes, ".png", "frames/huge.png");
      FAIL() << "route " << route << ": a 10-gigapixel header was accepted";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(e.file(), "frames/huge.png");
      EXPECT_NE(what.find("100000 x 100000"), std::string::npos) << what;
      EXPECT_NE(what.find(std::to_string(kMaxImagePixels)), std::string::npos) << what;
    }
  }
}

// Found by tests/fuzz/image_fuzz (each a timeout: OpenEXR allocated what a
// damaged header declared, gigabytes, while OIIO opened the file, before
// the pixel limit was checked): a real EXR's header with one field changed.
TEST_F(ImageIoTest, ExrHeadersAskingForGigabytesAreRefusedBeforeOpenExrSeesThem) {
  const auto good =
      WriteCodes<float>("small.exr", 3, std::vector<float>(3 * 16, 0.5f), OIIO::TypeDesc::FLOAT);
  std::string bytes;
  {
    std::ifstream in(good, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto put32 = [](std::string* b, size_t at, uint32_t v) {
    for (int k = 0; k < 4; ++k) (*b)[at + k] = char(v >> (8 * k));
  };
  const std::string data_window("dataWindow\0box2i\0", 17);
  const size_t at = bytes.find(data_window);
  ASSERT_NE(at, std::string::npos);
  const size_t value = at + data_window.size() + 4;  // after the int32 size
  struct Case {
    std::string name, bytes, expected;
  };
  std::vector<Case> cases;
  {  // a data window of 200000 x 200000 pixels (OpenEXR's buffers for 256 of its rows: 600 MB)
    std::string b = bytes;
    put32(&b, value + 8, 199999), put32(&b, value + 12, 199999);
    cases.push_back({"window", b, "200000 x 200000"});
  }
  {  // the window's attribute declares 2 GB of value
    std::string b = bytes;
    put32(&b, value - 4, 0x7fffff00u);
    cases.push_back({"attribute", b, "attribute 'dataWindow' declares 2147483392 bytes"});
  }
  {  // one row of 2^24 pixels: within the pixel limit, but 256 such rows are not
    std::string b = bytes;
    put32(&b, value, 0), put32(&b, value + 4, 0), put32(&b, value + 8, (1u << 24) - 1),
        put32(&b, value + 12, 0);
    cases.push_back({"row", b, "16777216 pixels x 3 channels a row"});
  }
  {  // the channel list declares a byte more than it holds (OpenEXR would read the next attribute from there)
    std::string b = bytes;
    const std::string channels("channels\0chlist\0", 16);
    const size_t c = b.find(channels);
    ASSERT_NE(c, std::string::npos);
    const size_t size_at = c + channels.size();
    uint32_t declared = 0;
    for (int k = 0; k < 4; ++k) declared |= uint32_t(uint8_t(b[size_at + k])) << (8 * k);
    put32(&b, size_at, declared + 1);
    cases.push_back({"chlist", b, "channel list does not fill"});
  }
  for (const Case& c : cases) {
    std::ofstream(dir_ / "bad.exr", std::ios::binary) << c.bytes;
    for (int route = 0; route < 2; ++route) {
      try {
        if (route == 0) DecodeImageRgb(c.bytes, ".exr", "frames/bad.exr");
        if (route == 1) ReadImageRgb(dir_ / "bad.exr", "frames/bad.exr");
        FAIL() << c.name << ", route " << route << ": accepted";
      } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "frames/bad.exr");
        EXPECT_NE(std::string(e.what()).find(c.expected), std::string::npos) << c.name << ": " << e.what();
      }
    }
  }
  EXPECT_EQ(DecodeImageRgb(bytes, ".exr", "small.exr").width, 16);  // the file unchanged still reads
}

TEST_F(ImageIoTest, ThePixelLimitCanBeLowered) {
  const auto path = WriteCodes<uint8_t>("row.png", 3, std::vector<uint8_t>(3 * 64, 9), OIIO::TypeDesc::UINT8);
  EXPECT_EQ(ReadImageRgb(path, "row.png", nullptr, 64).width, 64);  // exactly at the limit: read
  try {
    ReadImageRgb(path, "row.png", nullptr, 63);
    FAIL() << "64 pixels read under a limit of 63";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("64 x 1 = 64 pixels, the most lumiere reads is 63"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(ImageIoTest, TooManyChannelsAreRefused) {
  const int channels = kMaxImageChannels + 1;
  const auto path =
      WriteCodes<float>("deep.exr", channels, std::vector<float>(2 * channels, 0.5f), OIIO::TypeDesc::FLOAT);
  try {
    ReadImageRgb(path, "deep.exr");
    FAIL() << channels << " channels read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(channels) + " channels"), std::string::npos)
        << e.what();
  }
}

TEST_F(ImageIoTest, GreyWithAlphaKeepsTheGrey) {
  // Two channels (grey + alpha), channel 0 replicated; one row, so the
  // strip is as tall as the image. (Alpha is opaque: OIIO premultiplies.)
  const auto path = WriteCodes<uint8_t>("ga.png", 2, {10, 255, 200, 255}, OIIO::TypeDesc::UINT8);
  const Image image = ReadImageRgb(path, "ga.png");
  ASSERT_EQ(image.width, 2);
  for (int c = 0; c < 3; ++c) {
    EXPECT_FLOAT_EQ(image.at(0, 0, c), 10.0f / 255.0f);
    EXPECT_FLOAT_EQ(image.at(1, 0, c), 200.0f / 255.0f);
  }
}

// ReadImageHeader reads PNG and EXR headers without OpenImageIO (image_io.h):
// what it gives must be what OpenImageIO gives for the same file.
TEST_F(ImageIoTest, HeadersReadWithoutOpenImageIoAreOpenImageIosHeaders) {
  std::vector<fs::path> files;
  for (int channels : {1, 2, 3, 4}) {
    files.push_back(WriteCodes<uint8_t>("h8_" + std::to_string(channels) + ".png", channels,
                                        std::vector<uint8_t>(5 * channels, 9), OIIO::TypeDesc::UINT8));
    files.push_back(WriteCodes<uint16_t>("h16_" + std::to_string(channels) + ".png", channels,
                                         std::vector<uint16_t>(5 * channels, 999), OIIO::TypeDesc::UINT16));
    files.push_back(WriteCodes<float>("hh_" + std::to_string(channels) + ".exr", channels,
                                      std::vector<float>(5 * channels, 0.5f), OIIO::TypeDesc::HALF));
    files.push_back(WriteCodes<float>("hf_" + std::to_string(channels) + ".exr", channels,
                                      std::vector<float>(5 * channels, 0.5f), OIIO::TypeDesc::FLOAT));
  }
  // Integer EXR channels and a JPEG: read by the module's OpenImageIO.
  files.push_back(WriteCodes<uint32_t>("hu.exr", 3, std::vector<uint32_t>(15, 7), OIIO::TypeDesc::UINT32));
  files.push_back(WriteCodes<uint8_t>("hj.jpg", 3, std::vector<uint8_t>(15, 99), OIIO::TypeDesc::UINT8));
  if (const char* source = std::getenv("LUMIERE_SOURCE_DIR"))
    for (const char* frame : {"frame0.exr", "frame0.png"})
      files.push_back(fs::path(source) / "fixtures/cornell/bundle/frames" / frame);
  for (const auto& path : files) {
    auto input = OIIO::ImageInput::open(path.string());
    ASSERT_TRUE(input) << path;
    const OIIO::ImageSpec& spec = input->spec();
    const ImageHeader h = ReadImageHeader(path, path.filename().string());
    EXPECT_EQ(h.width, spec.width) << path;
    EXPECT_EQ(h.height, spec.height) << path;
    EXPECT_EQ(h.channels, spec.nchannels) << path;
    EXPECT_EQ(h.bits, spec.get_int_attribute("oiio:BitsPerSample", int(spec.format.size()) * 8)) << path;
    EXPECT_EQ(h.is_float, spec.format.is_floating_point()) << path;
    EXPECT_EQ(h.format, input->format_name()) << path;
  }
}

// WriteImage writes EXR with OpenEXR (image_io.h): the same file, as
// OpenImageIO reads it, as OpenImageIO writes it from the same floats.
TEST_F(ImageIoTest, ExrWrittenWithOpenExrReadsAsOpenImageIosOwn) {
  for (int channels : {1, 2, 3, 4})
    for (bool full_float : {false, true}) {
      Image image(5, 3, channels);
      for (size_t i = 0; i < image.pixels.size(); ++i)
        image.pixels[i] = 0.1f + float(i) / 3.0f - (i % 7 == 0 ? 2 : 0);
      const fs::path ours = dir_ / ("ours" + std::to_string(channels) + ".exr");
      WriteImage(ours, image, full_float);
      const fs::path theirs = dir_ / ("theirs" + std::to_string(channels) + ".exr");
      {
        auto out = OIIO::ImageOutput::create(theirs.string());
        OIIO::ImageSpec spec(image.width, image.height, channels,
                             full_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF);
        spec.attribute("compression", "zip");
        ASSERT_TRUE(out->open(theirs.string(), spec));
        ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data()));
        out->close();
      }
      auto read = [&](const fs::path& path, OIIO::ImageSpec* spec) {
        auto input = OIIO::ImageInput::open(path.string());
        EXPECT_TRUE(input) << path;
        *spec = input->spec();
        std::vector<float> values(image.pixels.size());
        EXPECT_TRUE(input->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, values.data()));
        return values;
      };
      OIIO::ImageSpec a, b;
      const std::vector<float> mine = read(ours, &a), reference = read(theirs, &b);
      const std::string what = std::to_string(channels) + (full_float ? " float" : " half");
      EXPECT_EQ(mine, reference) << what;
      EXPECT_EQ(a.channelnames, b.channelnames) << what;
      EXPECT_EQ(a.format, b.format) << what;
      EXPECT_EQ(a.get_string_attribute("compression"), "zip") << what;
      if (full_float) {
        EXPECT_EQ(mine, image.pixels) << what;
      }
    }
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << "temporary file left";
}

TEST_F(ImageIoTest, PngAndJpegGoThroughTheModule) {
  Image image(4, 2, 3);
  for (size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = float(i * 10) / 255.0f;
  WriteImage(dir_ / "w.png", image);
  ImageHeader header;
  const Image back = ReadImageRgb(dir_ / "w.png", "w.png", &header);
  ASSERT_EQ(back.pixels.size(), image.pixels.size());
  for (size_t i = 0; i < image.pixels.size(); ++i) EXPECT_NEAR(back.pixels[i], image.pixels[i], 1e-6) << i;
  EXPECT_EQ(header.format, "png");
  // A JPEG of one grey: its luma within a code or two of it.
  const auto jpeg = WriteCodes<uint8_t>("g.jpg", 3, std::vector<uint8_t>(3 * 16, 120), OIIO::TypeDesc::UINT8);
  const LumaCodes luma = ReadJpegLuma(jpeg, "g.jpg");
  ASSERT_EQ(luma.width, 16);
  ASSERT_EQ(luma.height, 1);
  ASSERT_EQ(luma.codes.size(), 16u);
  for (uint8_t code : luma.codes) EXPECT_NEAR(code, 120, 2);
  EXPECT_THROW(ReadJpegLuma(dir_ / "w.png.missing", "missing.jpg"), InputError);
}

// A JPEG's quantisation as libjpeg reads it: IJG's standard tables, which
// libjpeg scales to a quality, have DC steps 16 (luma) and 17 (chroma) at
// quality 50 and 3 and 3 at quality 90 ((step x (200 - 2 q) + 50) / 100).
TEST_F(ImageIoTest, AJpegsCodingIsItsTablesDcSteps) {
  for (const auto& [quality, luma, chroma] : {std::tuple{50, 16, 17}, std::tuple{90, 3, 3}}) {
    const fs::path path = dir_ / ("q" + std::to_string(quality) + ".jpg");
    const std::vector<uint8_t> codes(16 * 16 * 3, 100);
    auto out = OIIO::ImageOutput::create(path.string());
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(16, 16, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("Compression", "jpeg:" + std::to_string(quality));
    ASSERT_TRUE(out->open(path.string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, codes.data()));
    out->close();
    const JpegCoding coding = ReadJpegCoding(path, path.filename().string());
    EXPECT_EQ(coding.components, 3);
    EXPECT_EQ(coding.dc_step, (std::array<int, 3>{luma, chroma, chroma})) << quality;
    EXPECT_EQ(coding.colour, JpegCoding::Colour::kYCbCr);
  }
  std::ofstream(dir_ / "not.jpg") << "not a JPEG";
  try {
    ReadJpegCoding(dir_ / "not.jpg", "not.jpg");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not.jpg"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("Not a JPEG file"), std::string::npos) << e.what();  // libjpeg's own
  }
  EXPECT_THROW(ReadJpegCoding(dir_ / "missing.jpg", "missing.jpg"), InputError);
}

TEST_F(ImageIoTest, AModuleThatCannotBeLoadedIsAnErrorNamingItAndWhereItWasLooked) {
  const fs::path missing = dir_ / "nowhere" / codecs::kModuleFile;
  const fs::path text = dir_ / "text.so";
  std::ofstream(text) << "not a shared library";
  try {
    codecs::LoadModule({missing, text});
    FAIL() << "loaded a module from nothing";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(codecs::kModuleFile), std::string::npos) << what;
    EXPECT_NE(what.find(missing.string() + ": "), std::string::npos) << what;
    EXPECT_NE(what.find(text.string() + ": "), std::string::npos) << what;
    EXPECT_NE(what.find(codecs::kModuleVariable), std::string::npos) << what;
  }
  // Where this build put it is among the places looked.
  const codecs::Table& table = codecs::LoadModule(codecs::ModuleCandidates());
  EXPECT_EQ(table.abi_version, codecs::kAbiVersion);
}

}  // namespace
}  // namespace lumiere
