// The exporters on a one-quad scene: what each format says of a glossy and a
// mirror material, written atomically where the caller asked.
#include "export/exporters.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/base/json_field.h"
#include "core/base/text_file.h"
#include "core/io/obj_reader.h"

namespace lumiere {
namespace {

namespace fs = std::filesystem;

class ExportersTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lumiere-exporters-test-" + std::to_string(getpid()));
    fs::create_directories(dir_);
    std::ofstream(dir_ / "scene.obj") << "o floor\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"
                                      << "o mirror\nv 0 0 1\nv 1 0 1\nv 1 1 1\nf 5 6 7\n";
    Warnings warnings;
    scene_ = LoadScene(dir_ / "scene.obj", "scene", &warnings);
    ExportMaterial glossy;
    glossy.model = MaterialModel::kIsotropic;
    glossy.rd = {0.4, 0.3, 0.2};
    glossy.rs = {0.05, 0.05, 0.05};
    glossy.alpha_x = glossy.alpha_y = 0.1;
    ExportMaterial mirror;
    mirror.model = MaterialModel::kSpecular;
    mirror.rs = {0.9, 0.9, 0.9};
    materials_ = {glossy, mirror};
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path dir_;
  Scene scene_;
  std::vector<ExportMaterial> materials_;
};

TEST_F(ExportersTest, GltfHoldsOneMaterialPerObjectWithTheMappedParameters) {
  const nlohmann::json gltf = nlohmann::json::parse(Gltf(scene_, materials_, dir_));
  EXPECT_EQ(gltf["asset"]["version"], "2.0");
  ASSERT_EQ(gltf["materials"].size(), 2u);
  ASSERT_EQ(gltf["meshes"].size(), 2u);
  const GltfMapping glossy = MapToGltf(materials_[0]);
  const auto& pbr = gltf["materials"][0]["pbrMetallicRoughness"];
  EXPECT_NEAR(pbr["roughnessFactor"].get<double>(), glossy.roughness, 1e-6);
  EXPECT_NEAR(pbr["baseColorFactor"][0].get<double>(), glossy.base_color.x(), 1e-6);
  // The mirror is a metal (docs/export.md).
  EXPECT_NEAR(gltf["materials"][1]["pbrMetallicRoughness"]["metallicFactor"].get<double>(), 1.0, 1e-9);
}

TEST_F(ExportersTest, ObjWritesTheMtlBesideItWithTheMappedParameters) {
  WriteObj(scene_, materials_, dir_, dir_ / "room.obj", {});
  const std::string obj = ReadTextFile(dir_ / "room.obj", "room.obj");
  const std::string mtl = ReadTextFile(dir_ / "room.mtl", "room.mtl");
  EXPECT_NE(obj.find("mtllib room.mtl"), std::string::npos);
  EXPECT_NE(obj.find("o floor"), std::string::npos);
  EXPECT_NE(obj.find("f 1 2 3 4"), std::string::npos);
  EXPECT_NE(mtl.find("newmtl floor_lumiere"), std::string::npos);
  std::ostringstream ns;
  ns.precision(9);  // as the MTL writes its numbers
  ns << "Ns " << MapToMtl(materials_[0]).ns;
  EXPECT_NE(mtl.find(ns.str()), std::string::npos) << mtl;
  EXPECT_NE(mtl.find("Kd 0.4 0.3 0.2"), std::string::npos) << mtl;
}

// KHR_materials_ior and KHR_materials_specular give F0 = rs exactly:
// F0 = ((ior - 1) / (ior + 1))^2 specularColorFactor specularFactor.
TEST_F(ExportersTest, GltfDielectricF0IsTheRecoveredRs) {
  ExportMaterial coloured = materials_[0];
  coloured.rs = {0.10, 0.26, 0.62};
  const nlohmann::json gltf = nlohmann::json::parse(Gltf(scene_, {coloured, materials_[1]}, dir_));
  const auto& extensions = gltf["materials"][0]["extensions"];
  const double ior = extensions["KHR_materials_ior"]["ior"];
  const auto& specular = extensions["KHR_materials_specular"];
  EXPECT_EQ(specular["specularFactor"].get<double>(), 1.0);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(std::pow((ior - 1) / (ior + 1), 2) * specular["specularColorFactor"][c].get<double>(),
                coloured.rs[c], 1e-12);
  EXPECT_NEAR(specular["specularColorFactor"][2].get<double>(), 1.0, 1e-12);  // rs / max(rs)
}

// The camera node, applied as glTF says (node rotation and translation; the
// camera looking down its -z, +y up; yfov and aspectRatio), puts a world
// point where the registered pinhole camera does, in the +Y-up frame the
// meshes' nodes turn the scene into.
TEST_F(ExportersTest, GltfCameraSeesWhatTheRegisteredCameraSees) {
  ExportView view;
  view.camera.width = 640, view.camera.height = 480;
  view.camera.fx = 500, view.camera.fy = 500, view.camera.cx = 319.5, view.camera.cy = 239.5;
  view.cam_from_world.R =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1, 0.4).normalized()).toRotationMatrix() *
      Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  view.cam_from_world.t = {0.1, -0.2, 2.5};
  const nlohmann::json gltf = nlohmann::json::parse(Gltf(scene_, materials_, dir_, view));
  ASSERT_EQ(gltf["cameras"].size(), 1u);
  const nlohmann::json& node = gltf["nodes"].back();
  ASSERT_EQ(node["camera"], 0);
  const auto& r = node["rotation"];
  const Eigen::Quaterniond q(r[3].get<double>(), r[0].get<double>(), r[1].get<double>(), r[2].get<double>());
  const Eigen::Vector3d t(node["translation"][0].get<double>(), node["translation"][1].get<double>(),
                          node["translation"][2].get<double>());
  const double yfov = gltf["cameras"][0]["perspective"]["yfov"],
               aspect = gltf["cameras"][0]["perspective"]["aspectRatio"];
  EXPECT_NEAR(aspect, 640.0 / 480.0, 1e-12);
  // A mesh node's rotation: lumiere's +Z up as glTF's +Y up.
  const auto& m = gltf["nodes"][0]["rotation"];
  const Eigen::Quaterniond up(m[3].get<double>(), m[0].get<double>(), m[1].get<double>(), m[2].get<double>());
  for (const Eigen::Vector3d world : {Eigen::Vector3d(0.3, 0.2, 0.9), Eigen::Vector3d(-0.4, 0.5, 0.1)}) {
    const auto expected = view.camera.Project(view.cam_from_world * world);
    ASSERT_TRUE(expected);
    const Eigen::Vector3d local = q.inverse() * (up * world - t);  // in the glTF camera's frame
    ASSERT_LT(local.z(), 0);
    const double ndc_x = local.x() / (-local.z() * std::tan(yfov / 2) * aspect);
    const double ndc_y = local.y() / (-local.z() * std::tan(yfov / 2));
    // NDC [-1, 1] spans the image's edges, -0.5 to width - 0.5 (pixel centres at integers).
    EXPECT_NEAR((ndc_x + 1) / 2 * 640 - 0.5, expected->x(), 1e-9);
    EXPECT_NEAR((1 - ndc_y) / 2 * 480 - 0.5, expected->y(), 1e-9);
  }
}

// A .glb: the header, a JSON chunk and a BIN chunk whose length covers the
// buffer the JSON declares, each 4-byte aligned.
TEST_F(ExportersTest, GlbIsTheBinaryContainer) {
  const std::string glb = Glb(scene_, materials_, dir_);
  auto u32 = [&](size_t at) {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(uint8_t(glb[at + i])) << (8 * i);
    return v;
  };
  ASSERT_GE(glb.size(), 28u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_EQ(u32(4), 2u);
  EXPECT_EQ(u32(8), glb.size());
  const uint32_t json_length = u32(12);
  EXPECT_EQ(u32(16), 0x4E4F534Au);
  EXPECT_EQ(json_length % 4, 0u);
  const nlohmann::json doc = nlohmann::json::parse(glb.substr(20, json_length));
  EXPECT_FALSE(doc["buffers"][0].contains("uri"));
  const size_t bin = 20 + json_length;
  EXPECT_EQ(u32(bin + 4), 0x004E4942u);
  EXPECT_GE(u32(bin), doc["buffers"][0]["byteLength"].get<uint32_t>());
  EXPECT_EQ(bin + 8 + u32(bin), glb.size());
}

// A name with a newline (a glTF node may have one) cannot start a
// statement of its own in the OBJ or the MTL.
TEST_F(ExportersTest, ObjNamesCannotWriteStatements) {
  scene_.objects[0].name = "floor\nmap_Kd /etc/passwd\nf 1 2 3";
  WriteObj(scene_, materials_, dir_, dir_ / "room.obj", {});
  for (const char* file : {"room.obj", "room.mtl"}) {
    std::istringstream lines(ReadTextFile(dir_ / file, file));
    for (std::string line; std::getline(lines, line);)
      EXPECT_NE(line.rfind("map_Kd", 0), 0u) << file << ": " << line;
  }
  EXPECT_NE(ReadTextFile(dir_ / "room.obj", "room.obj").find("o floor_map_Kd /etc/passwd_f 1 2 3\n"),
            std::string::npos);
}

TEST_F(ExportersTest, MapsHoldEachParameterOfEachObject) {
  WriteMaps(scene_, materials_, dir_, dir_ / "maps", 2);
  const nlohmann::json index = ReadJsonFile(dir_ / "maps" / "maps.json", "maps.json");
  EXPECT_EQ(index["objects"]["floor"]["model"], "isotropic");
  for (const char* p : {"rd", "rs", "alpha"})
    for (const auto& file : index["objects"]["floor"]["files"][p])
      EXPECT_TRUE(fs::exists(dir_ / "maps" / file.get<std::string>())) << p;
  EXPECT_TRUE(index["objects"]["mirror"]["files"].contains("rs"));
  EXPECT_FALSE(index["objects"]["mirror"]["files"].contains("alpha"));
}

TEST_F(ExportersTest, JsonHoldsBothMappingsPerObject) {
  const nlohmann::json doc = nlohmann::json::parse(JsonExport(materials_, scene_, "materials.json"));
  EXPECT_EQ(doc["lumiere_export"]["materials"], "materials.json");
  EXPECT_EQ(doc["objects"].size(), 2u);
  EXPECT_EQ(doc["objects"]["floor"], MaterialJson(materials_[0]));
}

}  // namespace
}  // namespace lumiere
