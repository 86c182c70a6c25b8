// `lumiere register`'s work on a whole bundle: pick the frame to detect on,
// detect the tags (a fast decimated pass, then full resolution if it missed
// any), register, and render the index map and the usable-pixel mask.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/registration.h"
#include "calib/tag_detector.h"
#include "core/bundle.h"
#include "core/index_map.h"
#include "core/usable_mask.h"

namespace lumiere {

struct RegisterOptions {
  RegistrationOptions registration;
  // Refine the intrinsics even when camera.json gives them. Without
  // camera.json the focal length is always refined (kFocal at least).
  IntrinsicsRefinement refine_intrinsics = IntrinsicsRefinement::kNone;
  // Horizontal field of view assumed for the initial guess without
  // camera.json, degrees (the refinement tries 30-120 as well).
  double guess_hfov_deg = 60.0;
  int detector_threads = 1;
};

struct DetectionPass {
  double decimate = 2;
  size_t found = 0;
  double milliseconds = 0;
};

struct BundleRegistration {
  Registration registration;
  size_t frame = 0;                    // the frame detected on
  std::vector<TagDetection> detections;
  std::vector<DetectionPass> passes;
  bool from_known_pose = false;        // camera.json's pose, no tags used
  IndexMap index_map;
  UsableMask mask;
  int mask_radius = 0;
  GreyImage photo_grey;                // what was detected on (for the overlay)
};

// The frame detections run on: the first frame with integer codes (an 8- or
// 16-bit photo as the camera wrote it), else the first frame.
size_t DetectionFrame(const Bundle& bundle);

// An 8-bit grey picture of a frame for detection and display: integer frames
// as they are; float frames scaled so their 99th-percentile luminance is 0.9,
// then sRGB-encoded.
GreyImage FrameForDetection(const Bundle& bundle, size_t frame);

BundleRegistration RegisterBundle(const Bundle& bundle, const RegisterOptions& options);

// registration.json in the spec's form, plus what lumiere adds (notes,
// reliability, the detection passes, the mask radius).
nlohmann::json RegistrationJson(const Bundle& bundle, const BundleRegistration& r);

// Writes registration.json, index.png (16-bit), mask.png and overlay.png
// into `dir`, each atomically.
void WriteRegistration(const Bundle& bundle, const BundleRegistration& r, const std::filesystem::path& dir);

}  // namespace lumiere
