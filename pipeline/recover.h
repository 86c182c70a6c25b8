// The recovery pipeline behind `lumiere recover` (and `capture --then
// recover`): registration, the forward model, the ladder and the checks of
// each object's verdict; its result is written as the spec's material output
// (materials.json, maps/, synthetic.exr, difference.exr, registration.json,
// index.png, report.html). Nothing here prints: progress and notes go to the
// ProgressSink, and a cancelled run throws Cancelled with nothing written.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/inverse/inverse.h"
#include "core/inverse/ladder.h"
#include "core/io/material_model.h"
#include "core/render/forward.h"
#include "pipeline/progress.h"
#include "report/report.h"

namespace lumiere {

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
  std::vector<ObjectVerdict> objects;
  std::vector<ReportStage> stages;  // each stage's seconds and rays
  std::filesystem::path out;
};

RecoverResult Recover(RecoverRequest request, ProgressSink& progress, const CancelToken& cancel = {});

}  // namespace lumiere
