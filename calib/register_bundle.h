// `lumiere register`'s work on a whole bundle: pick the frame to detect on,
// detect the tags (a fast decimated pass, then full resolution if it missed
// any), register, and render the index map and the usable-pixel mask.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/edge_blur.h"
#include "calib/registration.h"
#include "calib/tag_detector.h"
#include "core/checks/usable_mask.h"
#include "core/io/bundle.h"
#include "core/render/index_map.h"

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
  // Reuse an earlier registration.json (`--registration FILE`): no
  // detection, no pose estimate; its camera must be for this photo's size.
  std::optional<std::filesystem::path> reuse;
  // Register every shot of the bundle, not only the one recovered from (a
  // pose per frame; shots whose poses differ are reported).
  bool every_shot = true;
};

// The pose of one shot (its detection frame) in a bundle of several.
struct ShotPose {
  int shot = 0;
  size_t frame = 0;
  bool registered = false;
  std::string why;  // when not registered
  Registration registration;
  double moved_m = 0;     // camera centre's distance from the reference shot's
  double turned_deg = 0;  // rotation from the reference shot's
};

struct DetectionPass {
  double decimate = 2;
  size_t found = 0;
  double milliseconds = 0;
  bool linear = false;      // on the frame in linear light (ReadDetectionPictures)
  size_t corners_from = 0;  // linear pass: the tags whose corners it gave
};

struct BundleRegistration {
  Registration registration;
  size_t frame = 0;  // the frame detected on
  std::vector<TagDetection> detections;
  std::vector<DetectionPass> passes;
  bool from_known_pose = false;  // camera.json's pose, no tags used
  std::string reused;            // the registration.json reused, if any
  std::vector<ShotPose> shots;   // every shot's own pose (bundles of several shots)
  IndexMap index_map;
  std::vector<size_t> seen_from_behind;  // per object, its pixels of index_map seen from behind
  UsableMask mask;
  int mask_radius = 0;
  GreyImage photo_grey;          // what was detected on (for the overlay)
  GreyImage photo_linear;        // the same in linear light (ReadDetectionPictures)
  std::optional<EdgeBlur> blur;  // measured at the used tags' edges (calib/edge_blur.h)
  // Per object, how far the pose's uncertainty moves the projection of what
  // the photo shows of it (1 sigma, RMS over its pixels' surface points,
  // ObjectProjectionSigmas); +inf where it shows nothing. Empty without a
  // pose covariance (a known or reused pose).
  std::vector<double> object_sigma_px;
};

// The objects' projection sigmas: for each object, up to kSigmaPoints of its
// pixels of `map` (evenly spread over them), each at the point of the model
// it sees (the ray at the map's depth), through ProjectionSigmaPx. The
// tags' depth alone (Registration::image_sigma_px) misses a pose whose
// rotation and translation cancel there: in the randomised family, with the
// tags on the far walls, objects at half the tags' depth moved up to 2.7 px
// where image_sigma_px read 0.3.
inline constexpr size_t kSigmaPoints = 64;
std::vector<double> ObjectProjectionSigmas(const Registration& registration, const IndexMap& map,
                                           size_t objects);

// The frame detections run on: the first frame with integer codes (an 8- or
// 16-bit photo as the camera wrote it), else the first frame.
size_t DetectionFrame(const Bundle& bundle);

// The two 8-bit grey pictures of a frame that detection uses, from one read
// of it. `grey` for detection and display: integer frames as they are (a
// JPEG's libjpeg luma, other files the Rec. 601 luma of their codes); float
// frames scaled so their 99th-percentile luminance is 0.9, then
// sRGB-encoded. `linear` the same in linear light, for the corners: an
// integer frame through its response (linear 1 at code 1), a float frame at
// that scale without the sRGB encoding.
struct DetectionPictures {
  GreyImage grey;
  GreyImage linear;
};
DetectionPictures ReadDetectionPictures(const Bundle& bundle, size_t frame);

// ReadDetectionPictures' `grey` alone.
GreyImage FrameForDetection(const Bundle& bundle, size_t frame);

// A linear-light pass at full resolution, in a window around each detected
// tag, gives the corners of the tags it finds again within
// kLinearCornerMatchPx of each corner (the gamma-encoded pass's bias is
// 0.2-0.3 px; a larger move is some other quad); the others keep the first
// pass's corners (in dark parts of a picture the linear 8 bits are too coarse
// for the detector). The ids and their decoding stay the first pass's.
inline constexpr double kLinearCornerMatchPx = 1.0;
DetectionPass CornersInLinearLight(const GreyImage& linear, const std::string& family, int threads,
                                   std::vector<TagDetection>* detections);

BundleRegistration RegisterBundle(const Bundle& bundle, const RegisterOptions& options);

// Reads a registration.json (the spec's fields: cam_from_world, camera,
// rms_px; lumiere's `reliable` and `tags` when present). Errors name the file
// and the field.
Registration ReadRegistration(const std::filesystem::path& path, const std::string& shown);

// Two poses differ (a camera that moved between shots) when the centres are
// more than this apart, or the rotation more than kShotTurnedDeg: ten times
// the registration's own error on the clean fixtures (5.5 mm, 0.09 degrees).
inline constexpr double kShotMovedM = 0.05;
inline constexpr double kShotTurnedDeg = 1.0;

// registration.json in the spec's form, plus what lumiere adds (notes,
// reliability, the detection passes, the mask radius).
nlohmann::json RegistrationJson(const Bundle& bundle, const BundleRegistration& r);

// Writes registration.json, index.png (16-bit), mask.png and overlay.png
// into `dir`, each atomically.
void WriteRegistration(const Bundle& bundle, const BundleRegistration& r, const std::filesystem::path& dir);

}  // namespace lumiere
