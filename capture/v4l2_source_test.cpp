// The V4L2 source against the driver model of fake_v4l2_device.h: the real
// capture code, a simulated kernel.
#include "capture/v4l2_source.h"

#include <gtest/gtest.h>
#include <linux/videodev2.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "capture/capture_session.h"
#include "capture/fake_v4l2_device.h"
#include "core/io/bundle.h"
#include "core/io/image_io.h"

namespace lumiere {
namespace {

std::unique_ptr<V4l2Source> Open(FakeV4l2Config config = {}, V4l2Options options = {},
                                 const std::string& path = "/dev/video0") {
  return std::make_unique<V4l2Source>(std::make_unique<FakeV4l2Device>(std::move(config)), path, options);
}

void ExpectCaptureError(const std::function<void()>& f, const std::string& fragment, CaptureFailure kind) {
  try {
    f();
    FAIL() << "no error";
  } catch (const CaptureError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(e.kind(), kind) << e.what();
  }
}

TEST(V4l2Source, OpenErrorsNameTheDeviceAndWhatToTry) {
  FakeV4l2Config config;
  config.devices = {"/dev/video0", "/dev/video1", "/dev/video2"};
  config.busy = {"/dev/video1"};
  config.denied = {"/dev/video2"};
  ExpectCaptureError([&] { Open(config, {}, "/dev/video9"); }, "/dev/video9: cannot open: no such device",
                     CaptureFailure::kDevice);
  ExpectCaptureError([&] { Open(config, {}, "/dev/video1"); }, "/dev/video1: cannot open: the device is busy",
                     CaptureFailure::kDevice);
  ExpectCaptureError([&] { Open(config, {}, "/dev/video2"); }, "permission denied", CaptureFailure::kDevice);
}

TEST(V4l2Source, NegotiatesTheFormatAndReadsBackWhatTheDriverSet) {
  V4l2Options options;
  options.width = 1000;
  options.height = 700;  // the driver has 640x480 and 1280x960 in YUYV
  const auto source = Open({}, options);
  EXPECT_EQ(source->pixel_format(), V4L2_PIX_FMT_YUYV);
  EXPECT_EQ(source->width(), 1280);
  EXPECT_EQ(source->height(), 960);
  FakeV4l2Config mjpeg_only;
  mjpeg_only.formats = {{V4L2_PIX_FMT_MJPEG, 640, 480}};
  EXPECT_EQ(Open(mjpeg_only)->pixel_format(), V4L2_PIX_FMT_MJPEG);
  FakeV4l2Config exotic;
  exotic.formats = {{V4L2_PIX_FMT_NV12, 640, 480}};
  ExpectCaptureError([&] { Open(exotic); }, "unsupported format", CaptureFailure::kRequest);
}

TEST(V4l2Source, ExposureInHundredMicrosecondUnitsAndGain) {
  const auto source = Open();
  const ExposureSettings applied = source->Configure({20000.0, 64.0});  // 20 ms = 200 units
  EXPECT_EQ(*applied.exposure_us, 20000.0);
  EXPECT_EQ(*applied.gain, 64.0);
  source->Start();
  const auto frame = source->Next(100);
  ASSERT_TRUE(frame);
  EXPECT_DOUBLE_EQ(*frame->exposure_time_s, 0.02);
  // The fake's grey: 0.25 x (200 / 100) x (64 / 32) = 1.0, Y = 235: white.
  EXPECT_NEAR(frame->rgb.at(10, 10, 0), 1.0, 0.01);
  ExpectCaptureError(
      [&] {
        source->Configure({5e6, std::nullopt});
      },
      "outside [1, 10000]", CaptureFailure::kRequest);
  FakeV4l2Config no_gain;
  no_gain.controls = {{V4L2_CID_EXPOSURE_AUTO, {0, 3, 3}}, {V4L2_CID_EXPOSURE_ABSOLUTE, {1, 10000, 100}}};
  ExpectCaptureError(
      [&] {
        Open(no_gain)->Configure({std::nullopt, 2.0});
      },
      "control not supported: gain", CaptureFailure::kRequest);
}

TEST(V4l2Source, SixtyFramesWithoutADrop) {
  const auto source = Open();
  source->Start();
  for (int i = 0; i < 60; ++i) {
    const auto frame = source->Next(100);
    ASSERT_TRUE(frame) << i;
    EXPECT_EQ(frame->sequence, uint32_t(i));
    EXPECT_NEAR(frame->timestamp_s, i / 60.0, 1e-6);
  }
  EXPECT_EQ(source->Dropped(), 0u);
}

TEST(V4l2Source, SequenceGapsAreCountedAsDroppedFrames) {
  FakeV4l2Config config;
  config.gaps = {5, 6, 20};
  const auto source = Open(config);
  source->Start();
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(source->Next(100));
  EXPECT_EQ(source->Dropped(), 3u);
}

TEST(V4l2Source, ATimeoutRestartsTheStreamAndTwoInARowFail) {
  FakeV4l2Config config;
  config.timeouts = {3};
  config.eagain = {7};
  auto device = std::make_unique<FakeV4l2Device>(config);
  FakeV4l2Device* fake = device.get();
  V4l2Source source(std::move(device), "/dev/video0");
  source.Start();
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(source.Next(100)) << i;
  EXPECT_EQ(fake->restarts(), 1);
  V4l2Options once;
  once.restarts = 0;
  FakeV4l2Config stuck;
  stuck.timeouts = {2};
  const auto failing = Open(stuck, once);
  failing->Start();
  ASSERT_TRUE(failing->Next(100));
  ASSERT_TRUE(failing->Next(100));
  ExpectCaptureError([&] { failing->Next(100); }, "no frame in 100 ms", CaptureFailure::kDevice);
}

TEST(V4l2Source, AVanishedDeviceEndsTheCaptureCleanly) {
  FakeV4l2Config config;
  config.vanish_at = 4;
  const auto source = Open(config);
  source->Start();
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(source->Next(100));
  EXPECT_FALSE(source->Next(100));
  EXPECT_NE(source->Ended().find("ENODEV"), std::string::npos);
}

TEST(V4l2Source, MjpegFramesUseBytesUsed) {
  FakeV4l2Config config;
  config.formats = {{V4L2_PIX_FMT_MJPEG, 320, 240}};
  const auto source = Open(config);
  source->Start();
  const auto frame = source->Next(100);
  ASSERT_TRUE(frame);
  EXPECT_EQ(frame->extension, ".jpg");
  ASSERT_GT(frame->encoded.size(), 100u);
  EXPECT_LT(frame->encoded.size(), 320u * 240u * 2u);  // not the whole buffer
  EXPECT_EQ(uint8_t(frame->encoded[0]), 0xFF);
  EXPECT_EQ(uint8_t(frame->encoded[1]), 0xD8);  // a JPEG's SOI marker
}

class CaptureSessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("lumiere_capture_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

TEST_F(CaptureSessionTest, ABracketWritesTheRightExposures) {
  const auto source = Open();
  CaptureOptions options;
  options.exposure_us = 10000;  // 100 units: the fake's mid-grey at gain 32
  options.gain = 32;
  options.bracket_stops = {-2, -1, 0, 1};
  const auto summary = RunCapture(*source, options, dir_ / "bundle", [] { return false; });
  EXPECT_EQ(summary.frames, 4);
  std::ifstream in(dir_ / "bundle" / "frames.json");
  const auto frames = nlohmann::json::parse(in)["frames"];
  ASSERT_EQ(frames.size(), 4u);
  const double expected[4] = {0.0025, 0.005, 0.01, 0.02};
  for (int i = 0; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(frames[i]["exposure_time_s"].get<double>(), expected[i]);
    EXPECT_EQ(frames[i]["shot"], i);
    EXPECT_EQ(frames[i]["analog_gain"], 32.0);
  }
  // The pictures show it: each stop doubles the grey (0.0625, 0.125, 0.25, 0.5 of white).
  Bundle b;
  b.root = dir_ / "bundle";
  b.frames = ParseFrames(nlohmann::json{{"frames", frames}}.dump(), "frames.json", b.root, nullptr);
  double previous = 0;
  for (const Frame& f : b.frames) {
    const Image image = ReadImageRgb(f.path, f.file);
    const double level = image.at(5, 5, 1);
    if (previous > 0) {
      EXPECT_NEAR(level / previous, 2.0, 0.15);
    }
    previous = level;
  }
}

TEST_F(CaptureSessionTest, AFailedCaptureWritesNothing) {
  FakeV4l2Config config;
  config.timeouts = {0};  // no frame ever comes
  V4l2Options no_restart;
  no_restart.restarts = 0;
  const auto source = Open(config, no_restart);
  EXPECT_THROW(RunCapture(*source, {}, dir_ / "bundle", [] { return false; }), CaptureError);
  EXPECT_TRUE(std::filesystem::is_empty(dir_));
  const auto interrupted = Open();
  CaptureOptions options;
  options.frames = 10;
  EXPECT_THROW(RunCapture(*interrupted, options, dir_ / "bundle", [] { return true; }), std::runtime_error);
  EXPECT_TRUE(std::filesystem::is_empty(dir_));
}

// With LUMIERE_TEST_DEVICE=/dev/videoN, the same code on a real camera.
TEST(V4l2Source, RealDeviceWhenOneIsNamed) {
  const char* device = std::getenv("LUMIERE_TEST_DEVICE");
  if (!device || std::string(device).rfind("/dev/", 0) != 0)
    GTEST_SKIP() << "set LUMIERE_TEST_DEVICE=/dev/videoN to test a real V4L2 camera";
  V4l2Source source(SystemV4l2Device(), device);
  source.Configure({});
  source.Start();
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(source.Next(2000)) << i;
}

}  // namespace
}  // namespace lumiere
