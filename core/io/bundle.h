// A capture bundle (docs/bundle_format.md): the folder that `lumiere capture`
// writes and every analysing command reads. LoadBundle validates all of it and
// turns every defect into an InputError naming the file and the line or field,
// or into a Warning when the bundle is still usable.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/base/error.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/geometry/scene.h"
#include "core/io/image.h"
#include "core/io/response.h"

namespace lumiere {

class JsonField;

// The AprilTag families libapriltag 3.3 provides.
const std::vector<std::string>& KnownTagFamilies();

struct Tag {
  int id = 0;
  double size = 0;  // edge of the black square, metres
  // World positions of the black square's outer corners in the library's
  // detection order p[0..3]: bottom-left, bottom-right, top-right, top-left.
  std::array<Eigen::Vector3d, 4> corners;

  // The printed side faces along (c1 - c0) x (c3 - c0).
  Eigen::Vector3d Normal() const;
  Eigen::Vector3d Centre() const;
};

struct PaperAlbedo {
  double white = 0.8;
  double black = 0.04;
};

struct TagSet {
  std::string family = "tag36h11";
  std::optional<PaperAlbedo> paper_albedo;
  std::vector<Tag> tags;

  const Tag* Find(int id) const;
};

struct CameraFile {
  Camera camera;
  std::optional<Rigid3d> cam_from_world;  // a known pose
};

struct Frame {
  std::string file;  // as written, relative to the bundle
  std::filesystem::path path;
  std::shared_ptr<const Response> response;
  std::optional<double> exposure_scale;  // linear value per unit radiance; nullopt = unknown
  int shot = 0;
  std::optional<double> exposure_time_s;
  std::optional<double> analog_gain;
  std::optional<std::string> timestamp;  // as written (a number or a string)
  std::optional<std::string> device;
  // lumiere's extensions (docs/radiometry.md), applied before any
  // measurement: a black level subtracted from the linear value, and a
  // flat field (relative sensitivity per pixel) it is divided by.
  std::optional<double> black_level;
  std::optional<std::string> flat_field;  // as written, relative to the bundle
  std::filesystem::path flat_field_path;
  ImageHeader header;
};

struct Bundle {
  std::filesystem::path root;
  int bundle_version = 1;
  Scene scene;
  std::string scene_file = "scene.obj";  // which of kSceneFiles the bundle has
  std::map<std::string, std::vector<std::string>> groups;
  std::optional<TagSet> tags;        // absent tags.json
  std::optional<CameraFile> camera;  // absent camera.json
  std::vector<Frame> frames;
  Warnings warnings;

  bool RenderOnly() const { return frames.empty(); }
  std::optional<Rigid3d> KnownPose() const { return camera ? camera->cam_from_world : std::nullopt; }
};

struct BundleOptions {
  // Read each frame's header to check its size against camera.json and the
  // other frames (costs a file open per frame, no decoding).
  bool check_images = true;
};

// The version of frames.json this lumiere reads.
inline constexpr int kBundleVersion = 1;

// A model extent (largest side of the bounding box, metres) outside
// [kMinPlausibleExtent, kMaxPlausibleExtent] gets a warning that suggests the
// likely unit mistake: rooms and objects that lumiere analyses span 0.1-100 m.
inline constexpr double kMinPlausibleExtent = 0.1;
inline constexpr double kMaxPlausibleExtent = 100.0;

// A tag whose corner distances differ from its `size` by more than this
// fraction gets a warning: 2% is twice what a ruler measurement of a printed
// 10 cm tag (1 mm) can be off.
inline constexpr double kTagShapeTolerance = 0.02;

Bundle LoadBundle(const std::filesystem::path& root, const BundleOptions& options = {});
// What a bundle holds besides its frames (a scene folder, as `lumiere serve`
// keeps its versions): the scene, groups.json, tags.json and camera.json,
// read and checked as LoadBundle reads them; `frames` empty. `shown_dir`
// names the folder in messages.
Bundle LoadSceneFolder(const std::filesystem::path& root, const std::string& shown_dir);

// The scene files a bundle may have, one of them (core/io/obj_reader.h,
// core/io/assimp_reader.h).
inline constexpr const char* kSceneFiles[] = {"scene.obj", "scene.gltf", "scene.glb", "scene.ply"};

// The bundle's scene file (scene.obj where it has none, for the error that
// names it); more than one is an InputError.
std::filesystem::path SceneFile(const std::filesystem::path& root);

// A scene file on its own (.obj, .gltf, .glb or .ply, what LoadBundle reads
// as the bundle's): read, faces wound against their neighbours turned,
// coplanar faces merged (core/geometry/surfaces.h), an empty scene refused,
// the scale checked (a warning). `shown_dir` names its folder in messages.
Scene LoadSceneFile(const std::filesystem::path& file, const std::string& shown_dir, Warnings* warnings);

// Readers of the single files, for tests and fuzzing. `file` names the file in
// errors; `bundle_root` resolves the paths that frames.json names.
TagSet ParseTags(const std::string& text, const std::string& file, Warnings* warnings);
CameraFile ParseCamera(const std::string& text, const std::string& file);
// The pieces camera.json and registration.json share: the intrinsics object
// (width, height, fx, fy, cx, cy, distortion) and a {"R", "t"} pose.
Camera ParseIntrinsics(const JsonField& object);
Rigid3d ParsePose(const JsonField& pose);
// And their writers: what the readers above read back exactly.
nlohmann::json IntrinsicsJson(const Camera& camera);
nlohmann::json PoseJson(const Rigid3d& pose);
std::map<std::string, std::vector<std::string>> ParseGroups(const std::string& text, const std::string& file,
                                                            const Scene& scene);
// Parses frames.json; response files are read from `bundle_root`.
std::vector<Frame> ParseFrames(const std::string& text, const std::string& file,
                               const std::filesystem::path& bundle_root, int* bundle_version);

// One frame as a capture records it in frames.json: the writer's side of
// ParseFrames, with the response by its name and the timestamp in seconds.
struct FrameRecord {
  std::string file;      // relative to the bundle
  std::string response;  // "srgb", "linear", or a response file
  int shot = 0;
  double timestamp_s = 0;
  std::string device;
  std::optional<double> exposure_scale;  // written as null when unknown
  std::optional<double> exposure_time_s, analog_gain;
};
// frames.json's text (bundle_version 1) for these frames.
std::string FramesJsonText(const std::vector<FrameRecord>& frames);

// The frame's pixels as radiance (linear / exposure_scale; linear alone when
// the scale is unknown), and a mask of saturated pixels (1 where any channel
// is at or past the response's saturation code).
// Pixels whose radiance is not finite (NaN or an infinity in the file, or
// from the response) are set to 0 and flagged as saturated too: no
// measurement or fit ever sees them (`non_finite` counts them).
// So are pixels with a channel below -(kNegativeSigmas x the frame's noise +
// its black level): a little under zero is noise about a dark value, more is
// a damaged or hand-made frame (`negative` counts them). The noise is the
// median absolute difference of horizontal neighbours (core/base/robust.h).
inline constexpr double kNegativeSigmas = 5.0;
struct RadianceImage {
  Image radiance;  // RGB, unit of Ke (or relative linear when !scale_known)
  std::vector<uint8_t> saturated;
  bool scale_known = false;
  size_t non_finite = 0;
  size_t negative = 0;
};
// Zeroes and flags (in `saturated`) the non-finite and the negative pixels of
// out->radiance, as LoadRadiance does (`black`: the black level in its unit).
void MaskUnusable(double black, RadianceImage* out);
// `values` / `header`, when given: the frame as read, before the response
// (core/checks/radiometric_check.h measures its noise on the codes).
RadianceImage LoadRadiance(const Bundle& bundle, const Frame& frame, Image* values = nullptr,
                           ImageHeader* header = nullptr);

// The farthest a camera may be from the model's centre, in model extents (at
// least 1 m): a room photographed from outside it is within a few; 1e20 m
// broke the ray caster.
inline constexpr double kMaxCameraDistance = 10.0;
// Why a pose cannot be this model's (the camera farther than
// kMaxCameraDistance extents, or not finite); nullopt when it can.
std::optional<std::string> ImplausiblePose(const Scene& scene, const Rigid3d& cam_from_world);

// exposure_scale (linear pixel value per unit of Ke) must lie in
// [kMinExposureScale, kMaxExposureScale]; and where it and an emitter's Ke are
// both known, the brightest emitter's pixel value (Ke x exposure_scale, its
// largest channel) must lie in [kMinEmitterPixel, kMaxEmitterPixel]: below,
// every lit surface would be under one code of an 8-bit photo; above, beyond
// what any camera's linear output holds. The fixtures' lamps are 1-160.
inline constexpr double kMinExposureScale = 1e-9;
inline constexpr double kMaxExposureScale = 1e9;
inline constexpr double kMinEmitterPixel = 1e-4;
inline constexpr double kMaxEmitterPixel = 1e6;
// Why the frames' exposure cannot be this scene's (see kMinEmitterPixel), with
// the field at fault; nullopt when it can.
struct FieldProblem {
  std::string field, why;
};
std::optional<FieldProblem> ImplausibleExposure(const Scene& scene, const std::vector<Frame>& frames);

// Warnings about a model's scale (see kMaxPlausibleExtent), empty when fine.
std::optional<std::string> ScaleWarning(double extent_m);

}  // namespace lumiere
