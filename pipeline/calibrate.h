// The calibrate stage behind `lumiere calibrate`: the camera's intrinsics
// (OpenCV's model, k1 k2 p1 p2 k3) from several views of a known target (a
// chessboard, a Kalibr-layout aprilgrid, or the tags of bundles), written as
// camera.json atomically with the calibration's summary in it
// (docs/calibration.md). Per-view notes and dropped views go to the sink.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/intrinsics.h"
#include "pipeline/progress.h"

namespace lumiere {

struct CalibrateRequest {
  std::vector<std::string> inputs;  // images of the target, or bundle folders (bundles)
  std::string out;                  // camera.json to write
  std::string chessboard;           // COLSxROWS inner corners, or ""
  std::string aprilgrid;            // COLSxROWS tags, or ""
  bool bundles = false;             // the inputs' tags are the target
  double square = 0;                // the chessboard's square side, metres
  double tag_size = 0;              // the aprilgrid's tag size, metres
  double spacing = 0;               // the aprilgrid's gap / tag size
  CalibrationOptions calibration;   // min_views, fix_aspect_ratio, fix_k3
};

struct CalibrateResult {
  Calibration calibration;
  std::vector<ViewCorners> views;
  nlohmann::json camera;   // camera.json as written
  nlohmann::json summary;  // its "calibration" field: target, RMS, per-view figures
};

CalibrateResult CalibrateCamera(const CalibrateRequest& request, ProgressSink& progress,
                                const CancelToken& cancel = {});

}  // namespace lumiere
