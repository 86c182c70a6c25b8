// libFuzzer target: every JSON reader of a bundle (tags.json, camera.json,
// frames.json, groups.json, response tables) on arbitrary bytes.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/base/json_field.h"
#include "core/io/bundle.h"
#include "core/io/response.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  lumiere::Warnings warnings;
  const lumiere::Scene empty_scene;
  // A folder with nothing in it: response files named by frames.json are not found.
  static const std::filesystem::path root = std::filesystem::temp_directory_path() / "lumiere_json_fuzz_root";
  static const bool made = std::filesystem::create_directories(root) || true;
  (void)made;
  try {
    lumiere::ParseTags(text, "tags.json", &warnings);
  } catch (const lumiere::InputError&) {
  }
  try {
    lumiere::ParseCamera(text, "camera.json");
  } catch (const lumiere::InputError&) {
  }
  try {
    lumiere::ParseFrames(text, "frames.json", root, nullptr);
  } catch (const lumiere::InputError&) {
  }
  try {
    lumiere::ParseGroups(text, "groups.json", empty_scene);
  } catch (const lumiere::InputError&) {
  }
  try {
    const auto json = lumiere::ParseJson(text, "response.json");
    lumiere::TableResponse table(lumiere::JsonField(json, "response.json"), "response.json");
    (void)table.ToLinear(0.5, 1);
  } catch (const lumiere::InputError&) {
  }
  return 0;
}
