// The lumiere side of the libcamera module (libcamera_module.h).
#include <memory>
#include <string>
#include <vector>

#include "capture/libcamera_module.h"
#include "capture/libcamera_source.h"
#include "core/base/module_loader.h"

namespace lumiere {
namespace {

const camera_module::Table& Module() {
  static const camera_module::Table* table = [] {
    using namespace camera_module;
#ifdef LUMIERE_LIBCAMERA_MODULE_BUILD_PATH
    const auto candidates =
        ModuleCandidates(kModuleFile, kModuleVariable, LUMIERE_LIBCAMERA_MODULE_BUILD_PATH);
#else
    const auto candidates = ModuleCandidates(kModuleFile, kModuleVariable, nullptr);
#endif
    std::string tried;
    const void* loaded = LoadModuleTable(candidates, "lumiere_libcamera_table", kAbiVersion, &tried);
    if (!loaded)
      throw CaptureError(std::string("cannot load lumiere's libcamera module ") + kModuleFile +
                         "; tried:" + tried + "\n(" + kModuleVariable + " may name its path)");
    return static_cast<const Table*>(loaded);
  }();
  return *table;
}

}  // namespace

std::vector<LibcameraCameraInfo> ListLibcameraCameras() {
  std::vector<LibcameraCameraInfo> out;
  std::string error;
  if (!Module().list(&out, &error)) throw CaptureError("libcamera: " + error);
  return out;
}

std::unique_ptr<FrameSource> OpenLibcameraSource(const std::string& camera, const LibcameraOptions& options) {
  std::string error;
  int code = int(CaptureFailure::kDevice);
  std::unique_ptr<FrameSource> source(Module().open(camera, options, &error, &code));
  if (!source) throw CaptureError(error, CaptureFailure(code));
  return source;
}

std::string LibcameraVersion() { return Module().version(); }

}  // namespace lumiere
