#include "capture/backends.h"

#include <gtest/gtest.h>

namespace lumiere {

TEST(CaptureBackends, V4l2IsAlwaysBuilt) {
  const auto backends = CaptureBackends();
  ASSERT_EQ(backends.size(), 2u);
  EXPECT_EQ(backends[0].name, "v4l2");
  EXPECT_TRUE(backends[0].built);
  EXPECT_FALSE(backends[0].version.empty());
}

TEST(CaptureBackends, LibcameraVersionMatchesTheBuild) {
  const auto backends = CaptureBackends();
  const CaptureBackend& libcamera = backends[1];
  EXPECT_EQ(libcamera.name, "libcamera");
#ifdef LUMIERE_HAVE_LIBCAMERA
  EXPECT_TRUE(libcamera.built);
  // CameraManager::version() reports e.g. "v0.0.3"; the build found 0.0.3.
  EXPECT_NE(libcamera.version.find(LUMIERE_LIBCAMERA_BUILD_VERSION), std::string::npos) << libcamera.version;
#else
  EXPECT_FALSE(libcamera.built);
  EXPECT_EQ(libcamera.version, "absent");
#endif
}

}  // namespace lumiere
