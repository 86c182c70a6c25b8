// Detection against the AprilTag project's own expected detections on its
// reference photographs (fixtures/peer/apriltag, see its README): corners
// within 0.15 px, the tolerance that README gives for Debian's libapriltag.
#include "calib/tag_detector.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace lumiere {
namespace {

std::string PeerDir() {
  const char* source = std::getenv("LUMIERE_SOURCE_DIR");
  return std::string(source ? source : ".") + "/fixtures/peer/apriltag";
}

struct Expected {
  int id;
  std::array<Eigen::Vector2d, 4> corners;  // OpenCV convention
};

std::vector<Expected> ReadExpected(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<Expected> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    Expected e;
    double p[8];
    const int n = std::sscanf(line.c_str(), "%d, (%lf %lf), (%lf %lf), (%lf %lf), (%lf %lf)", &e.id, &p[0],
                              &p[1], &p[2], &p[3], &p[4], &p[5], &p[6], &p[7]);
    EXPECT_EQ(n, 9) << line;
    for (int c = 0; c < 4; ++c) e.corners[c] = {p[2 * c] - 0.5, p[2 * c + 1] - 0.5};
    out.push_back(e);
  }
  return out;
}

double WorstCornerError(const Expected& e, const TagDetection& d) {
  double worst = 0;
  for (int c = 0; c < 4; ++c) worst = std::max(worst, (e.corners[c] - d.corners[c]).cwiseAbs().maxCoeff());
  return worst;
}

class PeerPhotos : public ::testing::TestWithParam<std::tuple<std::string, bool>> {};

TEST_P(PeerPhotos, ReproduceTheLibrarysExpectedDetections) {
  const auto& [name, decimated] = GetParam();
  TagDetectorOptions options;  // the library's defaults
  if (!decimated) {
    options.decimate = 1;
    options.refine_edges = false;
  }
  const TagDetector detector(options);
  const GreyImage image = ReadGreyImage(PeerDir() + "/" + name + ".jpg", name + ".jpg");
  const auto detections = detector.Detect(image);
  const auto expected =
      ReadExpected(PeerDir() + (decimated ? "/expected-default/" : "/expected-nodecimate/") + name + ".txt");
  ASSERT_EQ(detections.size(), expected.size());
  std::vector<bool> used(detections.size(), false);
  double worst = 0;
  for (const Expected& e : expected) {
    int best = -1;
    double best_error = 1e9;
    for (size_t i = 0; i < detections.size(); ++i) {
      if (used[i] || detections[i].id != e.id) continue;
      const double error = WorstCornerError(e, detections[i]);
      if (error < best_error) best_error = error, best = int(i);
    }
    ASSERT_GE(best, 0) << "no detection of id " << e.id;
    used[best] = true;
    EXPECT_LE(best_error, 0.15) << "id " << e.id << " at " << e.corners[0].transpose();
    worst = std::max(worst, best_error);
  }
  RecordProperty("worst_corner_error_px", std::to_string(worst));
}

INSTANTIATE_TEST_SUITE_P(AprilTag, PeerPhotos,
                         ::testing::Combine(::testing::Values("33369213973_9d9bb4cc96_c",
                                                              "34085369442_304b6bafd9_c",
                                                              "34139872896_defdb2f8d9_c"),
                                            ::testing::Bool()),
                         [](const auto& test) {
                           return std::get<0>(test.param).substr(0, 11) +
                                  (std::get<1>(test.param) ? "_default" : "_nodecimate");
                         });

TEST(TagDetector, RejectsBadOptions) {
  TagDetectorOptions options;
  options.family = "tag99h1";
  EXPECT_THROW(options.Check(), std::invalid_argument);
  options = {};
  options.decimate = 0.5;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  EXPECT_NO_THROW(TagDetectorOptions().Check());
}

TEST(TagDetector, EmptyAndBlankImagesGiveNoDetections) {
  const TagDetector detector({});
  EXPECT_TRUE(detector.Detect(GreyImage{}).empty());
  GreyImage blank{64, 48, std::vector<uint8_t>(64 * 48, 128)};
  EXPECT_TRUE(detector.Detect(blank).empty());
}

// Images of a few pixels a side, or one pixel high (the library's quad
// detection crashed on them), at full resolution and decimated: none found.
TEST(TagDetector, TinyImagesGiveNoDetectionsAndNoCrash) {
  for (double decimate : {1.0, 2.0, 4.0}) {
    TagDetectorOptions options;
    options.decimate = decimate;
    const TagDetector detector(options);
    for (auto [w, h] : {std::pair{1, 1}, {4, 4}, {1, 1000}, {1000, 1}, {3, 200}, {23, 23}, {40, 40}}) {
      GreyImage image{w, h, std::vector<uint8_t>(size_t(w) * h, 0)};
      for (size_t i = 0; i < image.pixels.size(); i += 3) image.pixels[i] = 255;  // edges to find quads on
      EXPECT_TRUE(detector.Detect(image).empty()) << w << " x " << h << " at decimation " << decimate;
    }
  }
}

}  // namespace
}  // namespace lumiere
