// The forward renderer against Blender Cycles on the fixtures, with the true
// materials and camera from truth.json: issue 5's goal on the Cornell box is
// a relative mean absolute radiance error <= 3% (the light and object edges
// left out).
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/bundle.h"
#include "core/forward.h"
#include "core/image_io.h"
#include "core/index_map.h"
#include "core/usable_mask.h"

namespace lumiere {
namespace {

std::string Fixture(const std::string& path) {
  const char* source = std::getenv("LUMIERE_SOURCE_DIR");
  return std::string(source ? source : ".") + "/fixtures/" + path;
}

double RelativeError(const std::string& name) {
  const Bundle bundle = LoadBundle(Fixture(name + "/bundle"));
  std::ifstream in(Fixture(name + "/truth.json"));
  const auto truth = nlohmann::json::parse(in);
  Rigid3d pose;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) pose.R(r, c) = truth["cam_from_world"]["R"][r][c];
    pose.t[r] = truth["cam_from_world"]["t"][r];
  }
  const Camera& camera = bundle.camera->camera;
  ForwardOptions options;
  options.radiosity.mesh.element_size = bundle.scene.Bounds().sizes().maxCoeff() / 16;  // recover's default
  const TagSet* tags = bundle.tags ? &*bundle.tags : nullptr;
  const ForwardModel forward(bundle.scene, tags, camera, pose, options);
  std::vector<Eigen::Vector3d> rho(bundle.scene.objects.size(), Eigen::Vector3d::Zero());
  for (size_t o = 0; o < rho.size(); ++o) {
    const auto& m = truth["materials"][bundle.scene.objects[o].name];
    if (m.contains("rd")) rho[o] = {m["rd"][0].get<double>(), m["rd"][1].get<double>(), m["rd"][2].get<double>()};
  }
  const ForwardResult result = forward.Render(rho, forward.SceneKe());
  const Image reference = ReadImageRgb(Fixture(name + "/bundle/frames/frame0.exr"), "frame0.exr");
  const double scale = truth["render"]["exposure_scale"];
  const IndexMap map = RenderIndexMap(bundle.scene, tags, camera, pose);
  UsableMaskOptions mask_options;
  mask_options.radius = 2;  // contours +- 1 pixel
  const UsableMask mask = ComputeUsableMask(map, mask_options);
  double difference = 0, sum = 0;
  for (size_t i = 0; i < mask.usable.size(); ++i) {
    const int object = int(map.ids[i]) - 1;
    if (!mask.usable[i] || object < 0 || object >= int(bundle.scene.objects.size()) ||
        bundle.scene.ObjectEmits(bundle.scene.objects[object]))
      continue;
    for (int c = 0; c < 3; ++c) {
      difference += std::abs(result.image.pixels[3 * i + c] - reference.pixels[3 * i + c] / scale);
      sum += reference.pixels[3 * i + c] / scale;
    }
  }
  return difference / sum;
}

TEST(ForwardVsCycles, CornellBoxWithinThreePercent) {
  const double error = RelativeError("cornell");
  RecordProperty("relative_error", std::to_string(error));
  EXPECT_LE(error, 0.03);
}

TEST(ForwardVsCycles, DiffuseRoomWithinThreePercent) {
  const double error = RelativeError("room_diffuse");
  RecordProperty("relative_error", std::to_string(error));
  EXPECT_LE(error, 0.03);
}

// The closed-form test's unit cube (rho 0.5, the ceiling emitting E = 1),
// rendered: the meshed solution against the continuous one.
TEST(ForwardVsCycles, UnitCubeWithEmittingCeilingWithinThreePercent) {
  const double error = RelativeError("cube_ceiling");
  RecordProperty("relative_error", std::to_string(error));
  EXPECT_LE(error, 0.03);
}

}  // namespace
}  // namespace lumiere
