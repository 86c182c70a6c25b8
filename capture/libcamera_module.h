// The interface between lumiere_capture (libcamera_loader.cpp) and the
// libcamera module, liblumiere_libcamera.so (libcamera_source.cpp): a table
// of functions, loaded with dlopen (core/base/module_loader.h) by the first call
// that needs a camera. Built together with lumiere (one compiler, one
// standard library), so the table passes C++ types. Its functions return
// errors, they do not throw; the source it opens is a FrameSource whose
// methods throw CaptureError as every source's do (GCC's type_info compares
// names, so the exe catches the module's CaptureError).
#pragma once

#include <string>
#include <vector>

#include "capture/frame_source.h"
#include "capture/libcamera_source.h"

namespace lumiere::camera_module {

// The table's layout; the loader refuses a module of another version.
inline constexpr int kAbiVersion = 1;

// The module's file name, and the environment variable that may name its path.
inline constexpr const char* kModuleFile = "liblumiere_libcamera.so";
inline constexpr const char* kModuleVariable = "LUMIERE_LIBCAMERA_MODULE";

struct Table {
  int abi_version;
  std::string (*version)();
  // ListLibcameraCameras(); false with *error.
  bool (*list)(std::vector<LibcameraCameraInfo>* out, std::string* error);
  // A new LibcameraSource (the caller owns it); null with *error and *code,
  // the CaptureFailure as an int.
  FrameSource* (*open)(const std::string& camera, const LibcameraOptions& options, std::string* error,
                       int* code);
};

}  // namespace lumiere::camera_module
