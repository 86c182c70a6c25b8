// The render stage behind `lumiere render`: the bundle's view with given
// materials, by radiosity (form factors by ray casting or a hemicube, or
// hierarchical radiosity), with a per-object radiance table. Writes the
// image and the table beside it (IMAGE.json), atomically. The bundle's
// warnings go to the ProgressSink.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/base/error.h"
#include "core/render/forward.h"
#include "core/render/hierarchical.h"
#include "pipeline/progress.h"

namespace lumiere {

struct RenderRequest {
  std::string bundle;     // the bundle folder
  std::string materials;  // a materials.json (the spec's material output)
  std::string out;        // the linear EXR to write; its table beside it
  std::string
      registration;  // camera and pose from this registration.json ("": camera.json's pose, else the tags)
  double element_size = 0;         // metres; 0: the model's largest extent / 16
  double max_memory_gib = 4;       // the form factors' (and the hierarchy's) limit: docs/reliability.md
  double scale = 1;                // the output's resolution as a fraction of the camera's
  std::string method = "raycast";  // raycast, hemicube, abuffer or hierarchical
  int hemicube_cells = 0;          // 0: the default
  ForwardOptions forward;
  HierarchicalOptions hierarchical;
};

struct RenderResult {
  nlohmann::json table;  // what the table file holds: elements, timings, per-object radiance
  std::filesystem::path table_file;
  int width = 0, height = 0;
  size_t elements = 0;
  double seconds = 0;  // since the call began
};

RenderResult Render(RenderRequest request, ProgressSink& progress, const CancelToken& cancel = {});

}  // namespace lumiere
