#include "core/image_io.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <OpenImageIO/imageio.h>

#include "core/error.h"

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
  fs::path WriteCodes(const std::string& name, int channels, const std::vector<T>& codes, OIIO::TypeDesc type) {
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

}  // namespace
}  // namespace lumiere
