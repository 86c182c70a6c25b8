#include "calib/register_bundle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <set>
#include <sstream>

#include "calib/edge_blur.h"
#include "calib/overlay.h"
#include "core/base/json_field.h"
#include "core/base/text_file.h"
#include "core/io/display.h"
#include "core/io/image_io.h"

namespace lumiere {

size_t DetectionFrame(const Bundle& bundle) {
  for (size_t i = 0; i < bundle.frames.size(); ++i)
    if (!bundle.frames[i].header.is_float) return i;
  return 0;
}

DetectionPictures ReadDetectionPictures(const Bundle& bundle, size_t frame) {
  const Frame& f = bundle.frames.at(frame);
  const std::string shown = (bundle.root / f.file).string();
  const Image rgb = ReadImageRgb(f.path, shown);
  DetectionPictures out;
  if (f.header.is_float) {
    const float scale = DisplayScale(rgb);
    out.grey = ToGrey(ToDisplay(rgb, scale));
    out.linear = LinearGrey(rgb, LinearResponse(), scale);
    return out;
  }
  // A JPEG's grey is its luma as libjpeg decodes it (ReadGreyImage, calib/grey_image.h).
  out.grey = f.header.format == "jpeg" ? ReadGreyImage(f.path, shown) : ToGrey(rgb);
  const Response& response = f.response ? *f.response : static_cast<const Response&>(SrgbResponse());
  out.linear = LinearGrey(rgb, response, 1.0 / response.ToLinear(1.0, 1));
  return out;
}

GreyImage FrameForDetection(const Bundle& bundle, size_t frame) {
  return ReadDetectionPictures(bundle, frame).grey;
}

namespace {

// The window of `image` around a detection: its corners' bounding box grown by
// half its size (the white border and some wall) and at least 8 px.
struct Window {
  int x0, y0, x1, y1;
};

Window AroundTag(const TagDetection& d, int width, int height) {
  Eigen::Vector2d lo = d.corners[0], hi = d.corners[0];
  for (const Eigen::Vector2d& c : d.corners) lo = lo.cwiseMin(c), hi = hi.cwiseMax(c);
  const double grow = std::max(8.0, 0.5 * (hi - lo).maxCoeff());
  return {std::max(0, int(std::floor(lo.x() - grow))), std::max(0, int(std::floor(lo.y() - grow))),
          std::min(width, int(std::ceil(hi.x() + grow)) + 1),
          std::min(height, int(std::ceil(hi.y() + grow)) + 1)};
}

GreyImage Crop(const GreyImage& image, const Window& w) {
  GreyImage out;
  out.width = w.x1 - w.x0;
  out.height = w.y1 - w.y0;
  out.pixels.resize(size_t(out.width) * out.height);
  for (int y = 0; y < out.height; ++y)
    std::copy_n(&image.pixels[size_t(y + w.y0) * image.width + w.x0], out.width,
                &out.pixels[size_t(y) * out.width]);
  return out;
}

}  // namespace

DetectionPass CornersInLinearLight(const GreyImage& linear, const std::string& family, int threads,
                                   std::vector<TagDetection>* detections) {
  TagDetectorOptions options;
  options.family = family;
  options.decimate = 1.0;
  options.threads = threads;
  const TagDetectorLease detector(options);
  const auto start = std::chrono::steady_clock::now();
  DetectionPass pass{1.0, 0, 0, true, 0};
  // Each tag again in its own window: a whole-frame pass costs several times
  // as much (400 vs 110 ms on room_grazing under load).
  for (TagDetection& d : *detections) {
    const Window w = AroundTag(d, linear.width, linear.height);
    if (w.x1 - w.x0 < 8 || w.y1 - w.y0 < 8) continue;
    const std::vector<TagDetection> found = detector->Detect(Crop(linear, w));
    const auto same = [&](const TagDetection& e) { return e.id == d.id; };
    if (std::count_if(found.begin(), found.end(), same) != 1) continue;
    ++pass.found;
    TagDetection again = *std::find_if(found.begin(), found.end(), same);
    const Eigen::Vector2d offset(w.x0, w.y0);
    double moved = 0;
    for (int c = 0; c < 4; ++c) {
      again.corners[c] += offset;
      moved = std::max(moved, (again.corners[c] - d.corners[c]).norm());
    }
    if (moved > kLinearCornerMatchPx) continue;
    d.corners = again.corners;
    d.centre = again.centre + offset;
    ++pass.corners_from;
  }
  pass.milliseconds =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return pass;
}

namespace {

std::vector<TagDetection> Detect(const GreyImage& image, const std::string& family, double decimate,
                                 int threads, std::vector<DetectionPass>* passes) {
  TagDetectorOptions options;
  options.family = family;
  options.decimate = decimate;
  options.threads = threads;
  const TagDetectorLease detector(options);
  const auto start = std::chrono::steady_clock::now();
  auto found = detector->Detect(image);
  passes->push_back(
      {decimate, found.size(),
       std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count()});
  return found;
}

// The detection frame of a shot: its first integer-coded frame, else its first.
size_t ShotFrame(const Bundle& bundle, int shot) {
  std::optional<size_t> first;
  for (size_t i = 0; i < bundle.frames.size(); ++i) {
    if (bundle.frames[i].shot != shot) continue;
    if (!bundle.frames[i].header.is_float) return i;
    if (!first) first = i;
  }
  return *first;
}

double RotationDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / M_PI;
}

}  // namespace

Registration ReadRegistration(const std::filesystem::path& path, const std::string& shown) {
  const nlohmann::json doc = ReadJsonFile(path.string(), shown);
  const JsonField top(doc, shown);
  top.ExpectObject();
  Registration r;
  r.cam_from_world = ParsePose(top["cam_from_world"]);
  r.camera = ParseIntrinsics(top["camera"]);
  if (auto rms = top.Optional("rms_px")) r.rms_px = rms->Number();
  if (auto reliable = top.Optional("reliable")) r.reliable = reliable->Boolean();
  if (auto tags = top.Optional("tags")) {
    for (size_t i = 0, n = tags->ArraySize(); i < n; ++i) {
      const JsonField t = (*tags)[i];
      TagFit fit;
      fit.id = t["id"].NonNegativeInteger();
      if (auto used = t.Optional("used")) fit.used = used->Boolean();
      if (auto rms = t.Optional("rms_px")) fit.rms_px = rms->Number();
      if (auto why = t.Optional("why")) fit.why = why->String();
      r.tags.push_back(fit);
    }
  }
  r.initialisation = "reused from " + shown;
  return r;
}

namespace {

// Registration on the photo's tags: a fast decimated detection pass; the
// full-resolution pass only when it missed a tag that tags.json lists
// (small tags vanish under decimation); corners refined in linear light.
void RegisterOnTags(const Bundle& bundle, const RegisterOptions& options, const Camera& camera,
                    bool intrinsics_known, BundleRegistration* out) {
  const std::string& family = bundle.tags->family;
  out->detections = Detect(out->photo_grey, family, 2.0, options.detector_threads, &out->passes);
  std::set<int> declared, found;
  for (const Tag& t : bundle.tags->tags) declared.insert(t.id);
  for (const TagDetection& d : out->detections)
    if (declared.count(d.id)) found.insert(d.id);
  if (found.size() < declared.size())
    out->detections = Detect(out->photo_grey, family, 1.0, options.detector_threads, &out->passes);
  out->passes.push_back(
      CornersInLinearLight(out->photo_linear, family, options.detector_threads, &out->detections));
  RegistrationOptions registration = options.registration;
  registration.intrinsics = options.refine_intrinsics;
  if (!intrinsics_known && registration.intrinsics == IntrinsicsRefinement::kNone)
    registration.intrinsics = IntrinsicsRefinement::kFocal;
  out->registration = Register(out->detections, *bundle.tags, camera, registration);
  std::set<int> missing = declared;
  for (const TagDetection& d : out->detections) missing.erase(d.id);
  if (!missing.empty()) {
    std::string list;
    for (int id : missing) list += (list.empty() ? "" : ", ") + std::to_string(id);
    out->registration.notes.push_back("tag(s) " + list +
                                      " of tags.json not detected (covered, out of view, too "
                                      "small, blurred or at a grazing angle)");
  }
}

// Shot `shot`'s pose: registered on its own detection frame with the
// reference's intrinsics (they are one camera), and how far it is from the
// reference shot's (a note when it moved).
ShotPose RegisterShot(const Bundle& bundle, const RegisterOptions& options, int shot,
                      BundleRegistration* out) {
  ShotPose pose;
  pose.shot = shot;
  pose.frame = ShotFrame(bundle, shot);
  if (pose.frame == out->frame) {
    pose.registered = true;
    pose.registration = out->registration;
  } else {
    try {
      const DetectionPictures pictures_of_shot = ReadDetectionPictures(bundle, pose.frame);
      std::vector<DetectionPass> passes;
      auto detections =
          Detect(pictures_of_shot.grey, bundle.tags->family, 1.0, options.detector_threads, &passes);
      CornersInLinearLight(pictures_of_shot.linear, bundle.tags->family, options.detector_threads,
                           &detections);
      RegistrationOptions registration = options.registration;
      registration.intrinsics = IntrinsicsRefinement::kNone;
      pose.registration = Register(detections, *bundle.tags, out->registration.camera, registration);
      pose.registered = true;
    } catch (const RegistrationError& e) {
      pose.why = e.what();  // an under-exposed bracket frame may show no tag
    }
  }
  if (pose.registered) {
    pose.moved_m = (pose.registration.cam_from_world.SourceOriginInTarget() -
                    out->registration.cam_from_world.SourceOriginInTarget())
                       .norm();
    pose.turned_deg = RotationDeg(pose.registration.cam_from_world.R, out->registration.cam_from_world.R);
    if (pose.moved_m > kShotMovedM || pose.turned_deg > kShotTurnedDeg) {
      std::ostringstream note;
      note << std::fixed << std::setprecision(0) << "shot " << shot << " (" << bundle.frames[pose.frame].file
           << ") was taken from another pose: " << pose.moved_m * 1000 << " mm and " << std::setprecision(2)
           << pose.turned_deg
           << " degrees from the reference shot's; each shot's pose is in registration.json's "
           << "frames";
      out->registration.notes.push_back(note.str());
    }
  }
  return pose;
}

}  // namespace

BundleRegistration RegisterBundle(const Bundle& bundle, const RegisterOptions& options) {
  options.registration.Check();
  BundleRegistration out;
  if (bundle.frames.empty()) throw RegistrationError("a render-only bundle has no photo to register");
  out.frame = DetectionFrame(bundle);
  DetectionPictures pictures = ReadDetectionPictures(bundle, out.frame);
  out.photo_grey = std::move(pictures.grey);
  out.photo_linear = std::move(pictures.linear);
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

  if (options.reuse) {
    const std::string shown = options.reuse->string();
    out.registration = ReadRegistration(*options.reuse, shown);
    out.reused = shown;
    if (auto why = ImplausiblePose(bundle.scene, out.registration.cam_from_world))
      throw InputError(shown, "field 'cam_from_world.t'", *why);
    const Camera& c = out.registration.camera;
    if (c.width != out.photo_grey.width || c.height != out.photo_grey.height)
      throw InputError(shown, "field 'camera'",
                       "the registration is for a " + std::to_string(c.width) + "x" +
                           std::to_string(c.height) + " photo; " + bundle.frames[out.frame].file + " is " +
                           std::to_string(out.photo_grey.width) + "x" +
                           std::to_string(out.photo_grey.height));
  } else if (!has_tags) {
    if (!bundle.KnownPose())
      throw RegistrationError(
          "no tags in tags.json and no known pose in camera.json: nothing to register with");
    out.from_known_pose = true;
    out.registration.cam_from_world = *bundle.KnownPose();
    out.registration.camera = camera;
    out.registration.initialisation = "camera.json cam_from_world (no tags)";
  } else {
    RegisterOnTags(bundle, options, camera, intrinsics_known, &out);
  }

  // A pose per shot.
  std::set<int> shot_ids;
  for (const Frame& f : bundle.frames) shot_ids.insert(f.shot);
  if (options.every_shot && has_tags && !options.reuse && !out.from_known_pose && shot_ids.size() > 1)
    for (int shot : shot_ids) out.shots.push_back(RegisterShot(bundle, options, shot, &out));

  if (has_tags && !out.from_known_pose) {
    out.blur = MeasureEdgeBlur(out.photo_linear, *bundle.tags, out.registration);
  }
  const TagSet* tags = has_tags ? &*bundle.tags : nullptr;
  out.index_map =
      RenderIndexMap(bundle.scene, tags, out.registration.camera, out.registration.cam_from_world);
  out.seen_from_behind = PixelsSeenFromBehind(bundle.scene, out.index_map);
  if (out.registration.pose_covariance)
    out.object_sigma_px =
        ObjectProjectionSigmas(out.registration, out.index_map, bundle.scene.objects.size());
  out.mask_radius = ContourRadius(out.registration.rms_px);
  UsableMaskOptions mask_options;
  mask_options.radius = out.mask_radius;
  out.mask = ComputeUsableMask(out.index_map, mask_options);
  return out;
}

std::vector<double> ObjectProjectionSigmas(const Registration& registration, const IndexMap& map,
                                           size_t objects) {
  std::vector<std::vector<size_t>> pixels(objects);
  for (size_t i = 0; i < map.ids.size(); ++i)
    if (map.ids[i] >= 1 && map.ids[i] <= objects && std::isfinite(map.depth[i]))
      pixels[map.ids[i] - 1].push_back(i);
  const Rigid3d world_from_cam = registration.cam_from_world.Inverse();
  std::vector<double> sigma(objects, INFINITY);
  for (size_t o = 0; o < objects; ++o) {
    std::vector<Eigen::Vector3d> points;
    const size_t n = pixels[o].size(), count = std::min(n, kSigmaPoints);
    for (size_t k = 0; k < count; ++k) {
      const size_t i = pixels[o][(2 * k + 1) * n / (2 * count)];  // evenly spread over them
      const auto ray = registration.camera.Unproject({double(i % map.width), double(i / map.width)});
      if (ray) points.push_back(world_from_cam * Eigen::Vector3d(ray->normalized() * map.depth[i]));
    }
    if (!points.empty()) sigma[o] = ProjectionSigmaPx(registration, points);
  }
  return sigma;
}

nlohmann::json RegistrationJson(const Bundle& bundle, const BundleRegistration& r) {
  using nlohmann::json;
  const Registration& reg = r.registration;
  json out = {{"cam_from_world", PoseJson(reg.cam_from_world)}, {"camera", IntrinsicsJson(reg.camera)}};
  out["rms_px"] = r.from_known_pose ? json(nullptr) : json(reg.rms_px);
  json tags = json::array();
  for (const TagFit& t : reg.tags) {
    json j = {{"id", t.id}, {"used", t.used}, {"margin", t.margin}};
    if (bundle.tags && bundle.tags->Find(t.id)) j["rms_px"] = t.rms_px;
    if (!t.used) j["why"] = t.why;
    tags.push_back(j);
  }
  // Declared tags the detector did not find (covered, out of view, too
  // small, blurred or grazing): listed, so that their absence is visible.
  if (bundle.tags && !r.from_known_pose && r.reused.empty()) {
    for (const Tag& declared : bundle.tags->tags) {
      bool seen = false;
      for (const TagFit& t : reg.tags) seen = seen || t.id == declared.id;
      if (!seen)
        tags.push_back({{"id", declared.id},
                        {"used", false},
                        {"why",
                         "declared in tags.json but not detected in the photo (covered, out of view, too "
                         "small, blurred or at a grazing angle)"}});
    }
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
  if (!r.from_known_pose && r.reused.empty()) {
    out["position_sigma_m"] = reg.position_sigma_m;
    out["rotation_sigma_deg"] = reg.rotation_sigma_deg;
    out["image_sigma_px"] = reg.image_sigma_px;
  }
  out["intrinsics_refined"] = reg.intrinsics_refined == IntrinsicsRefinement::kNone ? "none"
                              : reg.intrinsics_refined == IntrinsicsRefinement::kFocal
                                  ? "focal"
                                  : "focal, principal point, k1, k2";
  out["initialisation"] = reg.initialisation;
  out["notes"] = reg.notes;
  out["frame"] = bundle.frames.empty() ? json(nullptr) : json(bundle.frames[r.frame].file);
  json passes = json::array();
  for (const DetectionPass& p : r.passes) {
    json pass = {{"decimate", p.decimate}, {"found", p.found}, {"ms", p.milliseconds}};
    if (p.linear) pass["linear_light"] = true, pass["corners_from"] = p.corners_from;
    passes.push_back(pass);
  }
  out["detection_passes"] = passes;
  if (r.blur)
    out["edge_blur"] = {
        {"sigma_px", r.blur->sigma_px}, {"spread_px", r.blur->spread_px}, {"edges", r.blur->edges}};
  if (!r.reused.empty()) out["reused"] = r.reused;
  if (!r.shots.empty()) {
    json shots = json::array();
    for (const ShotPose& p : r.shots) {
      json j = {{"shot", p.shot}, {"file", bundle.frames[p.frame].file}, {"registered", p.registered}};
      if (p.registered) {
        const Rigid3d& T = p.registration.cam_from_world;
        json Rs = json::array();
        for (int i = 0; i < 3; ++i) Rs.push_back({T.R(i, 0), T.R(i, 1), T.R(i, 2)});
        const Eigen::Vector3d centre_world = T.SourceOriginInTarget();
        j["cam_from_world"] = {{"R", Rs}, {"t", {T.t.x(), T.t.y(), T.t.z()}}};
        j["camera_centre_world"] = {centre_world.x(), centre_world.y(), centre_world.z()};
        j["rms_px"] = p.registration.rms_px;
        j["reliable"] = p.registration.reliable;
        j["moved_m"] = p.moved_m;
        j["turned_deg"] = p.turned_deg;
      } else {
        j["why"] = p.why;
      }
      shots.push_back(j);
    }
    out["frames"] = shots;
  }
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
