// The exporters on a one-quad scene: what each format says of a glossy and a
// mirror material, written atomically where the caller asked.
#include "export/exporters.h"

#include <gtest/gtest.h>
#include <unistd.h>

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
  WriteObj(scene_, materials_, dir_, dir_ / "room.obj");
  const std::string obj = ReadTextFile(dir_ / "room.obj", "room.obj");
  const std::string mtl = ReadTextFile(dir_ / "room.mtl", "room.mtl");
  EXPECT_NE(obj.find("mtllib room.mtl"), std::string::npos);
  EXPECT_NE(obj.find("o floor"), std::string::npos);
  EXPECT_NE(obj.find("f 1 2 3 4"), std::string::npos);
  EXPECT_NE(mtl.find("newmtl floor_lumiere"), std::string::npos);
  std::ostringstream ns;
  ns << "Ns " << MapToMtl(materials_[0]).ns;
  EXPECT_NE(mtl.find(ns.str()), std::string::npos) << mtl;
  EXPECT_NE(mtl.find("Kd 0.4 0.3 0.2"), std::string::npos) << mtl;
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
