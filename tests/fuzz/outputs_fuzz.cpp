// libFuzzer target: the readers of lumiere's own outputs, which other tools
// may write or edit (docs/bundle_format.md): materials.json as render reads
// it (core/io/materials_file.h) and as export reads it
// (export/export_material.h), and registration.json (calib/register_bundle.h),
// on arbitrary bytes. Any input gives a value or an InputError.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "calib/register_bundle.h"
#include "core/base/json_field.h"
#include "core/io/materials_file.h"
#include "core/io/obj_reader.h"
#include "export/export_material.h"

namespace {

// Two objects, one textured-capable quad and an emitter, as materials.json names them.
const lumiere::Scene& FuzzScene() {
  static const lumiere::Scene scene = [] {
    lumiere::Warnings warnings;
    return lumiere::ParseObj(
               "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
               "o wall\nf 1/1 2/2 3/3 4/4\no lamp\nusemtl light\nf 4 3 2 1\n",
               "fuzz.obj", &warnings)
        .scene;
  }();
  return scene;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    lumiere::ParseMaterials(text, "materials.json", FuzzScene());
  } catch (const lumiere::InputError&) {
  }
  // export reads from a recover folder: maps must resolve inside it.
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("lumiere_outputs_fuzz_" + std::to_string(::getpid()));
  static const bool made = std::filesystem::create_directories(dir) || true;
  (void)made;
  try {
    const nlohmann::json doc = lumiere::ParseJson(text, "materials.json");
    lumiere::ReadExportMaterials((dir / "materials.json").string(), doc, FuzzScene());
  } catch (const lumiere::InputError&) {
  }
  const std::filesystem::path registration = dir / "registration.json";
  std::ofstream(registration, std::ios::binary | std::ios::trunc) << text;
  try {
    lumiere::ReadRegistration(registration, "registration.json");
  } catch (const lumiere::InputError&) {
  }
  return 0;
}
