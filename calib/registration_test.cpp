// Registration against synthetic detections: the true camera projects the
// declared tag corners (plus noise), and the recovered pose must match it.
#include "calib/registration.h"

#include <gtest/gtest.h>

#include <random>

#include "calib/register_bundle.h"

namespace lumiere {
namespace {

Camera TrueCamera() {
  Camera c;
  c.width = 640, c.height = 480;
  c.fx = c.fy = 500, c.cx = 319.5, c.cy = 239.5;
  c.distortion = {-0.05, 0.01, 0, 0, 0};
  return c;
}

Rigid3d TruePose() {
  // At (3.4, 0.35, 1.55) looking at (1.2, 2.5, 1.05), z up (the room fixture's view).
  return CamFromWorldLookingAt({3.4, 0.35, 1.55}, {1.2, 2.5, 1.05});
}

Tag MakeTag(int id, const Eigen::Vector3d& centre, const Eigen::Vector3d& right, const Eigen::Vector3d& up) {
  Tag t;
  t.id = id;
  t.size = 0.2;
  const double h = 0.1;
  t.corners = {centre - h * right - h * up, centre + h * right - h * up, centre + h * right + h * up,
               centre - h * right + h * up};
  return t;
}

TagSet RoomTags() {
  TagSet set;
  // Back wall (y = 3, facing -y: right = +x) and left wall (x = 0, facing +x: right = -y).
  set.tags = {
      MakeTag(0, {1.3, 3, 1.45}, {1, 0, 0}, {0, 0, 1}), MakeTag(1, {2.45, 3, 1.35}, {1, 0, 0}, {0, 0, 1}),
      MakeTag(2, {0, 1.6, 1.4}, {0, -1, 0}, {0, 0, 1}), MakeTag(3, {0, 2.4, 0.9}, {0, -1, 0}, {0, 0, 1})};
  return set;
}

std::vector<TagDetection> Detect(const TagSet& tags, const Camera& camera, const Rigid3d& pose,
                                 double noise_px, int seed = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_px);
  std::vector<TagDetection> out;
  for (const Tag& t : tags.tags) {
    TagDetection d;
    d.id = t.id;
    d.margin = 100;
    for (int c = 0; c < 4; ++c) {
      const auto p = camera.Project(pose * t.corners[c]);
      EXPECT_TRUE(p);
      d.corners[c] = *p + Eigen::Vector2d(noise(rng), noise(rng));
    }
    out.push_back(d);
  }
  return out;
}

double RotationErrorDegrees(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a * b.transpose()).angle() * 180 / M_PI;
}

double CentreError(const Rigid3d& a, const Rigid3d& b) {
  return (a.SourceOriginInTarget() - b.SourceOriginInTarget()).norm();
}

TEST(Registration, RecoversThePoseFromNoiselessCorners) {
  const TagSet tags = RoomTags();
  const Registration r = Register(Detect(tags, TrueCamera(), TruePose(), 0.0), tags, TrueCamera(), {});
  EXPECT_LT(r.rms_px, 1e-6);
  EXPECT_LT(CentreError(r.cam_from_world, TruePose()), 1e-6);
  EXPECT_LT(RotationErrorDegrees(r.cam_from_world.R, TruePose().R), 1e-6);
  for (const TagFit& t : r.tags) EXPECT_TRUE(t.used);
}

TEST(Registration, MeetsTheGoalsWithDetectorNoise) {
  // 0.1 px of corner noise, the detector's precision on sharp tags.
  const TagSet tags = RoomTags();
  const Registration r = Register(Detect(tags, TrueCamera(), TruePose(), 0.1), tags, TrueCamera(), {});
  EXPECT_LT(r.rms_px, 0.3);
  EXPECT_LT(CentreError(r.cam_from_world, TruePose()), 0.01);
  EXPECT_LT(RotationErrorDegrees(r.cam_from_world.R, TruePose().R), 0.1);
}

TEST(Registration, ResolvesASingleTagsAmbiguityFromTheOthers) {
  // Every tag alone has two IPPE solutions; with all four the right one wins.
  const TagSet tags = RoomTags();
  const Registration r = Register(Detect(tags, TrueCamera(), TruePose(), 0.05), tags, TrueCamera(), {});
  EXPECT_LT(CentreError(r.cam_from_world, TruePose()), 0.01);
}

TEST(Registration, RejectsAMovedTagAndSaysWhy) {
  TagSet declared = RoomTags();
  TagSet actual = declared;
  for (auto& c : actual.tags[2].corners) c += Eigen::Vector3d(0, 0.05, 0);  // moved 5 cm along the wall
  const Registration r = Register(Detect(actual, TrueCamera(), TruePose(), 0.1), declared, TrueCamera(), {});
  EXPECT_FALSE(r.tags[2].used);
  EXPECT_NE(r.tags[2].why.find("disagree"), std::string::npos);
  for (int i : {0, 1, 3}) EXPECT_TRUE(r.tags[i].used) << i;
  EXPECT_LT(CentreError(r.cam_from_world, TruePose()), 0.01);
  EXPECT_LT(r.rms_px, 0.3);
}

TEST(Registration, ReportsIdsNotInTagsJson) {
  const TagSet tags = RoomTags();
  auto detections = Detect(tags, TrueCamera(), TruePose(), 0.0);
  detections.push_back(detections[0]);
  detections.back().id = 42;
  const Registration r = Register(detections, tags, TrueCamera(), {});
  EXPECT_FALSE(r.tags.back().used);
  EXPECT_EQ(r.tags.back().why, "not in tags.json");
}

TEST(Registration, RefinesIntrinsicsFromAPoorGuess) {
  const TagSet tags = RoomTags();
  Camera guess = TrueCamera();
  guess.fx = guess.fy = 640;  // 27% off
  guess.distortion = {0, 0, 0, 0, 0};
  RegistrationOptions options;
  options.intrinsics = IntrinsicsRefinement::kFull;
  const Registration r = Register(Detect(tags, TrueCamera(), TruePose(), 0.0), tags, guess, options);
  EXPECT_EQ(r.intrinsics_refined, IntrinsicsRefinement::kFull);
  EXPECT_NEAR(r.camera.fx, 500, 0.5);
  EXPECT_LT(CentreError(r.cam_from_world, TruePose()), 0.005);
}

TEST(Registration, RefinesTheFocalLengthAlone) {
  const TagSet tags = RoomTags();
  Camera guess = TrueCamera();
  guess.fx = guess.fy = 400;
  RegistrationOptions options;
  options.intrinsics = IntrinsicsRefinement::kFocal;
  const Registration r = Register(Detect(tags, TrueCamera(), TruePose(), 0.1), tags, guess, options);
  EXPECT_NEAR(r.camera.fx, 500, 5);
  EXPECT_EQ(r.camera.cx, guess.cx);
  EXPECT_EQ(r.camera.distortion[0], guess.distortion[0]);
  EXPECT_LT(CentreError(r.cam_from_world, TruePose()), 0.02);
}

TEST(Registration, FailsClearlyWithoutUsableTags) {
  const TagSet tags = RoomTags();
  try {
    Register({}, tags, TrueCamera(), {});
    FAIL();
  } catch (const RegistrationError& e) {
    EXPECT_NE(std::string(e.what()).find("no AprilTag"), std::string::npos);
  }
  auto detections = Detect(tags, TrueCamera(), TruePose(), 0.0);
  for (auto& d : detections) d.id += 100;
  EXPECT_THROW(Register(detections, tags, TrueCamera(), {}), RegistrationError);
}

TEST(Registration, FailsClearlyWhenTheTagsDoNotFitTheCamera) {
  // camera.json's focal length 40% off and not refined: no pose fits.
  const TagSet tags = RoomTags();
  Camera wrong = TrueCamera();
  wrong.fx = wrong.fy = 700;
  try {
    const Registration r = Register(Detect(tags, TrueCamera(), TruePose(), 0.0), tags, wrong, {});
    EXPECT_FALSE(r.reliable) << "RMS " << r.rms_px;
    EXPECT_FALSE(r.notes.empty());
  } catch (const RegistrationError& e) {
    EXPECT_NE(std::string(e.what()).find("do not fit"), std::string::npos);
  }
}

// A pose uncertain only in its x translation (sigma 1 cm): a point at depth
// z moves fx x 0.01 / z pixels, so the tags' depth alone cannot speak for
// an object nearer the camera.
Registration UncertainSideways(Camera* camera) {
  camera->width = 64, camera->height = 48, camera->fx = camera->fy = 200, camera->cx = 31.5,
  camera->cy = 23.5;
  Registration r;
  r.camera = *camera;
  Eigen::Matrix<double, 6, 6, Eigen::RowMajor> cov = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>::Zero();
  cov(3, 3) = 0.01 * 0.01;
  r.pose_covariance = cov;
  return r;
}

TEST(ProjectionSigma, GoesAsOneOverDepth) {
  Camera camera;
  const Registration r = UncertainSideways(&camera);
  EXPECT_NEAR(ProjectionSigmaPx(r, {{0, 0, 2}}), 200 * 0.01 / 2, 1e-5);
  EXPECT_NEAR(ProjectionSigmaPx(r, {{0, 0, 2}, {0, 0, 4}}), std::sqrt((1.0 * 1.0 + 0.5 * 0.5) / 2), 1e-5);
  EXPECT_TRUE(std::isinf(ProjectionSigmaPx(r, {})));
  Registration without = r;
  without.pose_covariance.reset();
  EXPECT_TRUE(std::isinf(ProjectionSigmaPx(without, {{0, 0, 2}})));
}

TEST(ProjectionSigma, EachObjectAtItsOwnDepth) {
  Camera camera;
  const Registration r = UncertainSideways(&camera);
  IndexMap map;
  map.width = camera.width, map.height = camera.height;
  map.ids.assign(size_t(map.width) * map.height, 0);
  map.depth.assign(map.ids.size(), std::numeric_limits<float>::infinity());
  // Object 1 the left half at 2 m along each ray, object 2 the right half at
  // 4 m; object 3 shows nothing.
  for (int y = 0; y < map.height; ++y)
    for (int x = 0; x < map.width; ++x) {
      const size_t i = size_t(y) * map.width + x;
      map.ids[i] = x < map.width / 2 ? 1 : 2;
      map.depth[i] = x < map.width / 2 ? 2.0f : 4.0f;
    }
  const std::vector<double> sigma = ObjectProjectionSigmas(r, map, 3);
  ASSERT_EQ(sigma.size(), 3u);
  // Off the axis a point at 2 m along its ray is nearer than 2 m in z: a
  // little over fx x 0.01 / 2 (at most 2% at this field of view's corners).
  EXPECT_GT(sigma[0], 1.0);
  EXPECT_LT(sigma[0], 1.02);
  EXPECT_GT(sigma[1], 0.5);
  EXPECT_LT(sigma[1], 0.51);
  EXPECT_TRUE(std::isinf(sigma[2]));
}

}  // namespace
}  // namespace lumiere
