#include "calib/register_bundle.h"
#include "core/json_field.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "calib/overlay.h"
#include "core/display.h"
#include "core/image_io.h"
#include "core/text_file.h"

namespace lumiere {

size_t DetectionFrame(const Bundle& bundle) {
  for (size_t i = 0; i < bundle.frames.size(); ++i)
    if (!bundle.frames[i].header.is_float) return i;
  return 0;
}

GreyImage FrameForDetection(const Bundle& bundle, size_t frame) {
  const Frame& f = bundle.frames.at(frame);
  const std::string shown = (bundle.root / f.file).string();
  if (!f.header.is_float) return ReadGreyImage(f.path, shown);
  const Image linear = ReadImageRgb(f.path, shown);
  return ToGrey(ToDisplay(linear, DisplayScale(linear)));
}

namespace {

std::vector<TagDetection> Detect(const GreyImage& image, const std::string& family, double decimate, int threads,
                                 std::vector<DetectionPass>* passes) {
  TagDetectorOptions options;
  options.family = family;
  options.decimate = decimate;
  options.threads = threads;
  const TagDetector detector(options);
  const auto start = std::chrono::steady_clock::now();
  auto found = detector.Detect(image);
  passes->push_back({decimate, found.size(),
                     std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count()});
  return found;
}

}  // namespace

BundleRegistration RegisterBundle(const Bundle& bundle, const RegisterOptions& options) {
  options.registration.Check();
  BundleRegistration out;
  if (bundle.frames.empty()) throw RegistrationError("a render-only bundle has no photo to register");
  out.frame = DetectionFrame(bundle);
  out.photo_grey = FrameForDetection(bundle, out.frame);
  const bool has_tags = bundle.tags && !bundle.tags->tags.empty();

  Camera camera;
  const bool intrinsics_known = bundle.camera.has_value();
  if (intrinsics_known) {
    camera = bundle.camera->camera;
  } else {
    camera.width = out.photo_grey.width;
    camera.height = out.photo_grey.height;
    camera.fx = camera.fy = (camera.width / 2.0) / std::tan(options.guess_hfov_deg * M_PI / 360);
    camera.cx = (camera.width - 1) / 2.0;
    camera.cy = (camera.height - 1) / 2.0;
  }

  if (!has_tags) {
    if (!bundle.KnownPose())
      throw RegistrationError("no tags in tags.json and no known pose in camera.json: nothing to register with");
    out.from_known_pose = true;
    out.registration.cam_from_world = *bundle.KnownPose();
    out.registration.camera = camera;
    out.registration.initialisation = "camera.json cam_from_world (no tags)";
  } else {
    // A fast decimated pass; the full-resolution pass only when it missed a
    // tag that tags.json lists (small tags vanish under decimation).
    const std::string& family = bundle.tags->family;
    out.detections = Detect(out.photo_grey, family, 2.0, options.detector_threads, &out.passes);
    std::set<int> declared, found;
    for (const Tag& t : bundle.tags->tags) declared.insert(t.id);
    for (const TagDetection& d : out.detections)
      if (declared.count(d.id)) found.insert(d.id);
    if (found.size() < declared.size())
      out.detections = Detect(out.photo_grey, family, 1.0, options.detector_threads, &out.passes);
    RegistrationOptions registration = options.registration;
    registration.intrinsics = options.refine_intrinsics;
    if (!intrinsics_known && registration.intrinsics == IntrinsicsRefinement::kNone)
      registration.intrinsics = IntrinsicsRefinement::kFocal;
    out.registration = Register(out.detections, *bundle.tags, camera, registration);
  }

  const TagSet* tags = has_tags ? &*bundle.tags : nullptr;
  out.index_map = RenderIndexMap(bundle.scene, tags, out.registration.camera, out.registration.cam_from_world);
  out.mask_radius = ContourRadius(out.registration.rms_px);
  UsableMaskOptions mask_options;
  mask_options.radius = out.mask_radius;
  out.mask = ComputeUsableMask(out.index_map, mask_options);
  return out;
}

nlohmann::json RegistrationJson(const Bundle& bundle, const BundleRegistration& r) {
  using nlohmann::json;
  const Registration& reg = r.registration;
  json R = json::array();
  for (int i = 0; i < 3; ++i) R.push_back({reg.cam_from_world.R(i, 0), reg.cam_from_world.R(i, 1), reg.cam_from_world.R(i, 2)});
  const Camera& c = reg.camera;
  json out = {
      {"cam_from_world", {{"R", R}, {"t", {reg.cam_from_world.t.x(), reg.cam_from_world.t.y(), reg.cam_from_world.t.z()}}}},
      {"camera", {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy},
                  {"distortion", c.distortion}}},
  };
  out["rms_px"] = r.from_known_pose ? json(nullptr) : json(reg.rms_px);
  json tags = json::array();
  for (const TagFit& t : reg.tags) {
    json j = {{"id", t.id}, {"used", t.used}, {"margin", t.margin}};
    if (bundle.tags && bundle.tags->Find(t.id)) j["rms_px"] = t.rms_px;
    if (!t.used) j["why"] = t.why;
    tags.push_back(j);
  }
  out["tags"] = tags;
  json legend = json::object();
  for (const auto& [value, name] : IndexLegend(bundle.scene, bundle.tags ? &*bundle.tags : nullptr))
    legend[std::to_string(value)] = name.empty() ? json(nullptr) : json(name);
  out["index_legend"] = legend;
  // lumiere's additions (readers that do not know them ignore them).
  const Eigen::Vector3d centre = reg.cam_from_world.SourceOriginInTarget();
  out["camera_centre_world"] = {centre.x(), centre.y(), centre.z()};
  out["reliable"] = reg.reliable;
  out["intrinsics_refined"] = reg.intrinsics_refined == IntrinsicsRefinement::kNone    ? "none"
                              : reg.intrinsics_refined == IntrinsicsRefinement::kFocal ? "focal"
                                                                                       : "focal, principal point, k1, k2";
  out["initialisation"] = reg.initialisation;
  out["notes"] = reg.notes;
  out["frame"] = bundle.frames.empty() ? json(nullptr) : json(bundle.frames[r.frame].file);
  json passes = json::array();
  for (const DetectionPass& p : r.passes) passes.push_back({{"decimate", p.decimate}, {"found", p.found}, {"ms", p.milliseconds}});
  out["detection_passes"] = passes;
  out["mask"] = {{"contour_radius_px", r.mask_radius}, {"unthickened", r.mask.unthickened}};
  json pixels = json::object();
  size_t usable_total = 0;
  std::map<uint16_t, size_t> usable;
  for (size_t i = 0; i < r.mask.usable.size(); ++i)
    if (r.mask.usable[i]) ++usable[r.index_map.ids[i]], ++usable_total;
  for (const auto& [value, count] : r.index_map.Counts())
    pixels[std::to_string(value)] = {{"seen", count}, {"usable", usable[value]}};
  out["pixels"] = pixels;
  return out;
}

void WriteRegistration(const Bundle& bundle, const BundleRegistration& r, const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  const IndexMap& map = r.index_map;
  WriteImageU16(dir / "index.png", map.width, map.height, 1, map.ids);
  Image mask(map.width, map.height, 1);
  for (size_t i = 0; i < r.mask.usable.size(); ++i) mask.pixels[i] = r.mask.usable[i];
  WriteImage(dir / "mask.png", mask);
  WriteImage(dir / "overlay.png", DrawRegistrationOverlay(r.photo_grey, r));
  WriteFileAtomic(dir / "registration.json", ToJsonText(RegistrationJson(bundle, r), 1) + "\n");
}

}  // namespace lumiere
