// libFuzzer target: the OBJ and MTL readers must turn any input into a scene,
// warnings or an InputError; never a crash, a hang or undefined behaviour.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/io/obj_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  lumiere::Warnings warnings;
  try {
    lumiere::ObjFile obj = lumiere::ParseObj(text, "fuzz.obj", &warnings);
    (void)obj.scene.TriangleCount();
  } catch (const lumiere::InputError&) {
  }
  try {
    lumiere::ParseMtl(text, "fuzz.mtl", &warnings);
  } catch (const lumiere::InputError&) {
  }
  return 0;
}
