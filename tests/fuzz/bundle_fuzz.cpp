// libFuzzer target, run outside CI (tests/fuzz/run_bundles, an hour): whole
// small bundles through `recover` (pipeline/recover.h) at a small budget. The
// input is the bundle's files separated by a NUL byte: scene.obj, scene.mtl,
// tags.json, camera.json, frames.json, then the frame (PNG bytes); missing
// parts are left out. Any input ends in a result, an InputError, a
// LimitError or a runtime error; never a crash, a hang, undefined behaviour
// or a file outside the output folder.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/base/error.h"
#include "pipeline/progress.h"
#include "pipeline/recover.h"

namespace fs = std::filesystem;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fs::path root =
      fs::temp_directory_path() / ("lumiere_bundle_fuzz_" + std::to_string(::getpid()));
  const fs::path bundle = root / "bundle", out = root / "out";
  std::error_code ec;
  fs::remove_all(root, ec);
  fs::create_directories(bundle / "frames");
  const char* names[] = {"scene.obj",   "scene.mtl",   "tags.json",
                         "camera.json", "frames.json", "frames/frame0.png"};
  size_t start = 0, part = 0;
  for (size_t i = 0; i <= size && part < 6; ++i) {
    if (i < size && (data[i] != 0 || part == 5)) continue;
    std::ofstream(bundle / names[part], std::ios::binary)
        .write(reinterpret_cast<const char*>(data + start), std::streamsize(i - start));
    start = i + 1, ++part;
  }
  lumiere::RecoverRequest request;
  request.bundle = bundle.string();
  request.out = out.string();
  request.budget = 2;
  request.max_memory_gib = 0.25;
  lumiere::SilentProgress quiet;
  try {
    lumiere::Recover(request, quiet);
  } catch (const lumiere::InputError&) {
  } catch (const std::runtime_error&) {
  }
  // Nothing beside the two folders.
  for (const auto& entry : fs::directory_iterator(root, ec))
    if (entry.path() != bundle && entry.path() != out) __builtin_trap();
  return 0;
}
