// What of the libcamera source runs without a camera: the manager starts
// and lists what it sees, and asking for a camera that is not there is a
// clear error. With LUMIERE_TEST_DEVICE=libcamera:N the same code captures
// from a real camera (frames, and a bracket confirmed by metadata).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#ifdef LUMIERE_HAVE_LIBCAMERA
#include "capture/libcamera_source.h"
#endif

namespace lumiere {
namespace {

#ifdef LUMIERE_HAVE_LIBCAMERA
TEST(LibcameraSource, AMissingCameraIsAClearError) {
  const auto cameras = ListLibcameraCameras();
  const std::string index = std::to_string(cameras.size());  // one past the last
  try {
    const auto source = OpenLibcameraSource(index);
    FAIL() << "opened camera " << index << " of " << cameras.size();
  } catch (const CaptureError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("libcamera:" + index + ": no such camera"), std::string::npos) << message;
    EXPECT_NE(message.find("sees " + std::to_string(cameras.size()) + " camera(s)"), std::string::npos)
        << message;
    EXPECT_EQ(e.kind(), CaptureFailure::kDevice);
  }
  EXPECT_THROW(OpenLibcameraSource("no-such-camera-id"), CaptureError);
}

TEST(LibcameraSource, RealCameraWhenOneIsNamed) {
  const char* device = std::getenv("LUMIERE_TEST_DEVICE");
  if (!device || std::string(device).rfind("libcamera:", 0) != 0)
    GTEST_SKIP() << "set LUMIERE_TEST_DEVICE=libcamera:0 to test a real libcamera camera";
  const auto opened = OpenLibcameraSource(std::string(device).substr(10));
  FrameSource& source = *opened;
  source.Configure({});
  source.Start();
  auto first = source.Next(5000);
  ASSERT_TRUE(first);
  ASSERT_TRUE(first->exposure_time_s) << "the metered exposure is recorded";
  // Doubling the metered exposure shows in the metadata of the frames kept.
  const double base_us = *first->exposure_time_s * 1e6;
  source.Configure({base_us / 2, first->analog_gain});
  const auto halved = source.Next(5000);
  ASSERT_TRUE(halved);
  ASSERT_TRUE(halved->exposure_time_s);
  EXPECT_NEAR(*halved->exposure_time_s * 1e6, base_us / 2, std::max(0.02 * base_us / 2, 100.0));
  source.Stop();
}
#endif

}  // namespace
}  // namespace lumiere
