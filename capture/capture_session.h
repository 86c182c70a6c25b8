// The capture loop (the thin loop of libcamera's `cam`): configure the
// source, take the frames (or an exposure bracket), and write a bundle in
// the spec's form, atomically (a staging folder renamed at the end: a failed
// or interrupted capture leaves nothing).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "capture/frame_source.h"

namespace lumiere {

// The files a capture takes from its scene folder (CaptureOptions::scene),
// where they exist.
inline constexpr const char* kSceneFolderFiles[] = {"scene.obj", "scene.mtl",   "scene.gltf",
                                                    "scene.bin", "scene.glb",   "scene.ply",
                                                    "tags.json", "camera.json", "groups.json"};

struct CaptureOptions {
  int frames = 1;                     // per exposure; 0: until the source ends (replay)
  std::optional<double> exposure_us;  // manual exposure; the base of a bracket
  std::optional<double> gain;
  std::vector<double> bracket_stops;           // e.g. -2 -1 0 1 2 (needs exposure_us)
  std::optional<std::filesystem::path> scene;  // scene.obj, scene.mtl, tags.json, camera.json, groups.json
  int timeout_ms = 2000;
  void Check() const;  // throws CaptureError (code 2)
};

struct CaptureSummary {
  int frames = 0;
  uint64_t dropped = 0;
  double seconds = 0;
  std::string ended;  // why the source ended early, if it did
};

CaptureSummary RunCapture(FrameSource& source, const CaptureOptions& options,
                          const std::filesystem::path& out, const std::function<bool()>& interrupted);

}  // namespace lumiere
