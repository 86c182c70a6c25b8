#include "core/io/bundle.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/io/bundle_paths.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

// Expects `f` to throw an InputError at `where` mentioning `fragment`.
template <typename F>
void ExpectInputError(F f, const std::string& where, const std::string& fragment) {
  try {
    f();
    FAIL() << "no error; expected one at " << where;
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), where) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

const char* kTag = R"({"id": 3, "size": 0.1, "corners": [[0,0,0],[0.1,0,0],[0.1,0.1,0],[0,0.1,0]]})";

TEST(Tags, ReadsTheSpecExample) {
  Warnings warnings;
  const TagSet set =
      ParseTags(std::string(R"({"family": "tag36h11", "paper_albedo": {"white": 0.8, "black": 0.04},
                                              "tags": [)") +
                    kTag + "]}",
                "tags.json", &warnings);
  EXPECT_TRUE(warnings.empty());
  ASSERT_EQ(set.tags.size(), 1u);
  EXPECT_EQ(set.tags[0].id, 3);
  EXPECT_DOUBLE_EQ(set.paper_albedo->black, 0.04);
  // (c1 - c0) x (c3 - c0) = x * y = +z.
  EXPECT_TRUE(set.tags[0].Normal().isApprox(Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(set.Find(3));
  EXPECT_FALSE(set.Find(4));
}

TEST(Tags, RejectsUnknownFamiliesAndDuplicateIds) {
  Warnings w;
  ExpectInputError([&] { ParseTags(R"({"family": "tag99h1", "tags": []})", "tags.json", &w); },
                   AtField("family"), "unknown tag family 'tag99h1'");
  ExpectInputError(
      [&] { ParseTags(std::string(R"({"tags": [)") + kTag + "," + kTag + "]}", "tags.json", &w); },
      AtField("tags[1].id"), "listed twice");
  ExpectInputError(
      [&] { ParseTags(R"({"tags": [{"id": 1, "size": 0.1, "corners": [[0,0,0]]}]})", "tags.json", &w); },
      AtField("tags[0].corners"), "4 corners");
}

TEST(Tags, WarnsWhenCornersAreNotASquareOfTheirSize) {
  Warnings warnings;
  ParseTags(R"({"tags": [{"id": 1, "size": 0.2, "corners": [[0,0,0],[0.1,0,0],[0.1,0.1,0],[0,0.1,0]]}]})",
            "tags.json", &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].where, AtField("tags[0].corners"));
}

TEST(CameraJson, ReadsIntrinsicsAndPose) {
  const CameraFile c = ParseCamera(R"({"width": 640, "height": 480, "fx": 355.6, "fy": 355.6,
      "cx": 319.5, "cy": 239.5, "distortion": [0.1, -0.01, 0, 0],
      "cam_from_world": {"R": [[1,0,0],[0,0,-1],[0,1,0]], "t": [0, 1, 2]}})",
                                   "camera.json");
  EXPECT_EQ(c.camera.width, 640);
  EXPECT_DOUBLE_EQ(c.camera.distortion[0], 0.1);
  EXPECT_DOUBLE_EQ(c.camera.distortion[4], 0.0);
  ASSERT_TRUE(c.cam_from_world);
  EXPECT_DOUBLE_EQ(c.cam_from_world->t.z(), 2.0);
}

TEST(CameraJson, ErrorsNameTheField) {
  ExpectInputError([] { ParseCamera(R"({"width": "640"})", "camera.json"); }, AtField("width"),
                   "expected an integer, got a string");
  ExpectInputError(
      [] {
        ParseCamera(R"({"width": 640, "height": 480, "fx": 0, "fy": 1, "cx": 0, "cy": 0})", "camera.json");
      },
      AtField("fx"), "a positive number");
  ExpectInputError(
      [] {
        ParseCamera(R"({"width": 640, "height": 480, "fx": 1, "fy": 1, "cx": 0, "cy": 0,
                                       "cam_from_world": {"R": [[2,0,0],[0,1,0],[0,0,1]], "t": [0,0,0]}})",
                    "camera.json");
      },
      AtField("cam_from_world.R"), "not a rotation matrix");
  ExpectInputError(
      [] {
        ParseCamera(R"({"width": 640, "height": 480, "fx": 1, "fy": 1, "cx": 0, "cy": 0,
                                       "distortion": [1, 2, 3]})",
                    "camera.json");
      },
      AtField("distortion"), "k1, k2, p1, p2, k3");
}

class FramesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("lumiere_frames_" + std::to_string(::getpid()));
    fs::create_directories(root_ / "frames");
  }
  void TearDown() override { fs::remove_all(root_); }
  // frames/a.exr of `width` x 1 float RGB pixels, read as a linear frame of exposure_scale 1.
  RadianceImage RadianceOf(const std::vector<float>& values, int width) {
    const fs::path exr = root_ / "frames" / "a.exr";
    auto out = OIIO::ImageOutput::create(exr.string());
    EXPECT_TRUE(out->open(exr.string(), OIIO::ImageSpec(width, 1, 3, OIIO::TypeDesc::FLOAT)));
    EXPECT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, values.data()));
    out->close();
    Bundle b;
    b.root = root_;
    b.frames =
        ParseFrames(R"({"frames": [{"file": "frames/a.exr", "response": "linear", "exposure_scale": 1}]})",
                    "frames.json", root_, nullptr);
    return LoadRadiance(b, b.frames[0]);
  }
  fs::path root_;
};

TEST_F(FramesTest, ReadsFramesAndDefaults) {
  int version = 0;
  const auto frames = ParseFrames(R"({"bundle_version": 1, "frames": [
      {"file": "frames/a.png", "response": "srgb", "exposure_scale": 2.0, "shot": 0, "exposure_time_s": 0.01},
      {"file": "frames/a.exr", "response": "linear", "shot": 0},
      {"file": "frames/b.png", "response": "gamma:2.2", "exposure_scale": null}]})",
                                  "frames.json", root_, &version);
  EXPECT_EQ(version, 1);
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(*frames[0].exposure_scale, 2.0);
  EXPECT_EQ(frames[1].shot, 0);
  EXPECT_FALSE(frames[2].exposure_scale);
  EXPECT_EQ(frames[2].shot, 2);  // no shot id: a shot of its own
  EXPECT_EQ(frames[2].response->Name(), "gamma:2.2");
}

// What a capture writes (FramesJsonText), ParseFrames reads back.
TEST_F(FramesTest, WrittenFramesReadBack) {
  FrameRecord first;
  first.file = "frames/frame0000.png", first.response = "srgb", first.shot = 0, first.timestamp_s = 1.5;
  first.device = "/dev/video0", first.exposure_time_s = 0.01, first.analog_gain = 2;
  FrameRecord second;
  second.file = "frames/frame0001.exr", second.response = "linear", second.shot = 3;
  second.device = "replay", second.exposure_scale = 4.0;
  int version = 0;
  const auto frames = ParseFrames(FramesJsonText({first, second}), "frames.json", root_, &version);
  EXPECT_EQ(version, 1);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].file, first.file);
  EXPECT_EQ(frames[0].response->Name(), "srgb");
  EXPECT_FALSE(frames[0].exposure_scale);  // written as null: unknown
  EXPECT_EQ(*frames[0].exposure_time_s, 0.01);
  EXPECT_EQ(*frames[0].analog_gain, 2.0);
  EXPECT_EQ(*frames[0].device, "/dev/video0");
  EXPECT_EQ(std::stod(*frames[0].timestamp), 1.5);
  EXPECT_EQ(frames[1].shot, 3);
  EXPECT_EQ(*frames[1].exposure_scale, 4.0);
  EXPECT_FALSE(frames[1].exposure_time_s);
  EXPECT_EQ(frames[1].response->Name(), "linear");
}

TEST_F(FramesTest, RejectsPathsThatLeaveTheBundle) {
  for (const char* bad : {"../outside.png", "/etc/passwd", "frames/../../x.png"}) {
    ExpectInputError(
        [&] {
          ParseFrames(std::string(R"({"frames": [{"file": ")") + bad + R"(", "response": "srgb"}]})",
                      "frames.json", root_, nullptr);
        },
        AtField("frames[0].file"), "leaves the bundle folder");
  }
  // A symbolic link inside the bundle that points out of it.
  fs::create_directory_symlink(fs::temp_directory_path(), root_ / "frames" / "escape");
  EXPECT_FALSE(ResolveInside(root_, "frames/escape/x.png"));
  EXPECT_TRUE(ResolveInside(root_, "frames/./a.png"));
}

TEST_F(FramesTest, RejectsBadResponsesAndVersions) {
  ExpectInputError(
      [&] {
        ParseFrames(R"({"frames": [{"file": "frames/a.png", "response": "curve.json"}]})", "frames.json",
                    root_, nullptr);
      },
      AtField("frames[0].response"), "nor a response file in the bundle");
  ExpectInputError(
      [&] {
        ParseFrames(R"({"frames": [{"file": "frames/a.png", "response": "gamma:0"}]})", "frames.json", root_,
                    nullptr);
      },
      AtField("frames[0].response"), "positive number");
  ExpectInputError(
      [&] { ParseFrames(R"({"bundle_version": 7, "frames": []})", "frames.json", root_, nullptr); },
      AtField("bundle_version"), "newer than this lumiere reads");
  ExpectInputError(
      [&] {
        ParseFrames(R"({"frames": [{"file": "frames/a.png", "response": "srgb", "exposure_scale": -1}]})",
                    "frames.json", root_, nullptr);
      },
      AtField("frames[0].exposure_scale"), "a positive number");
}

TEST_F(FramesTest, RadianceIsLinearOverExposureScale) {
  // One sRGB pixel of code 188 (v = 188/255) and one saturated.
  const fs::path png = root_ / "frames" / "a.png";
  auto out = OIIO::ImageOutput::create(png.string());
  const uint8_t codes[6] = {188, 188, 188, 255, 10, 10};
  ASSERT_TRUE(out->open(png.string(), OIIO::ImageSpec(2, 1, 3, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, codes));
  out->close();
  Bundle b;
  b.root = root_;
  b.frames =
      ParseFrames(R"({"frames": [{"file": "frames/a.png", "response": "srgb", "exposure_scale": 0.5}]})",
                  "frames.json", root_, nullptr);
  const RadianceImage r = LoadRadiance(b, b.frames[0]);
  const double v = 188.0 / 255.0;
  const double linear = std::pow((v + 0.055) / 1.055, 2.4);
  EXPECT_NEAR(r.radiance.at(0, 0, 0), linear / 0.5, 1e-6);
  EXPECT_TRUE(r.scale_known);
  EXPECT_EQ(r.saturated[0], 0);
  EXPECT_EQ(r.saturated[1], 1);
}

// A float frame with NaN and infinite pixels: zero radiance there, flagged
// unusable (with the saturated), counted; its finite pixels as they are.
TEST_F(FramesTest, NonFinitePixelsAreLeftOut) {
  const RadianceImage r =
      RadianceOf({0.5f, 0.5f, 0.5f, NAN, 0.1f, 0.1f, 0.2f, INFINITY, 0.2f, -INFINITY, 1.f, 1.f}, 4);
  EXPECT_EQ(r.non_finite, 3u);
  EXPECT_EQ(r.saturated, (std::vector<uint8_t>{0, 1, 1, 1}));
  EXPECT_FLOAT_EQ(r.radiance.at(0, 0, 1), 0.5f);
  for (int x = 1; x < 4; ++x)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(r.radiance.at(x, 0, c), 0.f) << x << " " << c;
}

// Negative pixels: a little under zero (within the noise) is kept, far under
// it is left out and counted.
TEST_F(FramesTest, NegativePixelsBeyondTheNoiseAreLeftOut) {
  const int width = 64;
  std::vector<float> values;
  for (int x = 0; x < width; ++x)
    for (int c = 0; c < 3; ++c) values.push_back(0.01f * ((x * 7 + c * 3) % 5 - 2));  // noise of about 0.014
  for (int c = 0; c < 3; ++c) values[10 * 3 + c] = -1.f, values[20 * 3 + c] = -0.5f;
  values[30 * 3 + 1] = -0.02f;  // one channel a little under: noise
  const RadianceImage r = RadianceOf(values, width);
  EXPECT_EQ(r.negative, 2u);
  EXPECT_EQ(r.non_finite, 0u);
  EXPECT_EQ(r.saturated[10], 1);
  EXPECT_EQ(r.saturated[20], 1);
  EXPECT_EQ(r.saturated[30], 0);
  EXPECT_EQ(r.radiance.at(10, 0, 0), 0.f);
  EXPECT_FLOAT_EQ(r.radiance.at(30, 0, 1), -0.02f);
}

TEST(Scale, SuggestsTheLikelyUnitMistake) {
  EXPECT_FALSE(ScaleWarning(5.0));
  EXPECT_NE(ScaleWarning(20000.0)->find("millimetres (20.0"), std::string::npos);
  EXPECT_EQ(ScaleWarning(20000.0)->find("centimetres"), std::string::npos);
  EXPECT_NE(ScaleWarning(500.0)->find("centimetres (5.0"), std::string::npos);
  EXPECT_TRUE(ScaleWarning(0.01));
}

}  // namespace
}  // namespace lumiere
