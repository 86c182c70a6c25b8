// The recovery pipeline behind `lumiere recover` (and `capture --then
// recover`): registration, the forward model, the ladder and the checks of
// each object's verdict; its result is written as the spec's material output
// (materials.json, maps/, synthetic.exr, difference.exr, registration.json,
// index.png, report.html). Nothing here prints: progress and notes go to the
// ProgressSink, and a cancelled run throws Cancelled with nothing written.
#pragma once

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/inverse/inverse.h"
#include "core/inverse/ladder.h"
#include "core/io/material_model.h"
#include "core/render/forward.h"
#include "pipeline/progress.h"
#include "report/report.h"

namespace lumiere {

// What a process that recovers photo after photo of one scene keeps between
// them (lumiere serve's worker, service/worker.h): the scene's forward
// geometry (occluders, form factors, tracer) and the pixel geometry of the
// last view. A recovery takes the geometry when the bundle's files other
// than its frames and camera.json (the scene, its materials and textures,
// tags.json, groups.json) are byte for byte the last one's, with the same
// element size and no --budget (whose plan changes the forward options);
// and the pixel geometry as well when the camera's intrinsics are the same
// and the new pose is within the last registration's expected error (1
// sigma of rotation and of the camera's position). Not thread-safe: one
// recovery at a time.
class RecoverCache {
 public:
  struct Entry {
    std::string key;
    std::shared_ptr<const ForwardGeometry> geometry;
    Camera camera;
    Rigid3d cam_from_world;
    double rotation_sigma_deg = 0, position_sigma_m = 0;
    std::shared_ptr<const PixelGeometry> pixels;
  };
  std::optional<Entry> last;
};

struct RecoverRequest {
  std::string bundle;  // the bundle folder
  std::string out;     // the output folder, written as a whole (or not at all)
  ForwardOptions forward;
  DiffuseRecoveryOptions recovery;
  LadderOptions ladder;
  double element_size = 0;    // metres; 0: the model's largest extent / 16
  double max_memory_gib = 4;  // the form factors' (and the hierarchy's) limit: docs/reliability.md
  std::string registration;   // reuse this registration.json (no detection)
  bool single_frame = false;  // read one frame even when the shots form a bracket
  double budget = 0;  // seconds for the whole run (core/render/budget.h); 0: the defaults, no deadline
  // Replace `out` even when it is a folder that is not an earlier lumiere
  // output (never when it is the bundle or holds it: core/base/output_folder.h).
  bool force = false;
  RecoverCache* cache = nullptr;  // kept between recoveries (a warm process), or none
};

// One object's verdict, as materials.json states it.
struct ObjectVerdict {
  std::string name;
  MaterialModel model = MaterialModel::kDiffuse;  // the chosen rung's, or emitter, unobserved
  bool reliable = true;
  std::string why;  // the reasons it is not reliable (or a note), "; "-separated
};

struct RecoverResult {
  nlohmann::json materials;  // materials.json as written
  // What came from the cache: the forward geometry, and the pixel geometry too.
  bool reused_geometry = false, reused_pixels = false;
  std::vector<ObjectVerdict> objects;
  std::vector<ReportStage> stages;  // each stage's seconds and rays
  std::filesystem::path out;
};

RecoverResult Recover(RecoverRequest request, ProgressSink& progress, const CancelToken& cancel = {});

}  // namespace lumiere
