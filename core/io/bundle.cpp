#include "core/io/bundle.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <tuple>

#include "core/base/format.h"
#include "core/base/json_field.h"
#include "core/base/robust.h"
#include "core/base/text_file.h"
#include "core/geometry/surfaces.h"
#include "core/io/assimp_reader.h"
#include "core/io/bundle_paths.h"
#include "core/io/image_io.h"
#include "core/io/obj_reader.h"

namespace lumiere {
namespace fs = std::filesystem;

const std::vector<std::string>& KnownTagFamilies() {
  static const std::vector<std::string> families = {"tag36h11",       "tag36h10",         "tag25h9",
                                                    "tag16h5",        "tagCircle21h7",    "tagCircle49h12",
                                                    "tagCustom48h12", "tagStandard41h12", "tagStandard52h13"};
  return families;
}

Eigen::Vector3d Tag::Normal() const {
  return (corners[1] - corners[0]).cross(corners[3] - corners[0]).normalized();
}

Eigen::Vector3d Tag::Centre() const { return (corners[0] + corners[1] + corners[2] + corners[3]) / 4.0; }

const Tag* TagSet::Find(int id) const {
  for (const Tag& t : tags)
    if (t.id == id) return &t;
  return nullptr;
}

namespace {

Eigen::Vector3d Vector3(const JsonField& f) {
  const auto a = f.Numbers<3>();
  return {a[0], a[1], a[2]};
}

// The bundle folder as the user named it, without a trailing slash.
std::string ShownDir(const fs::path& root) {
  std::string r = root.string();
  while (r.size() > 1 && r.back() == '/') r.pop_back();
  return r;
}

std::string Shown(const fs::path& root, const std::string& name) { return ShownDir(root) + "/" + name; }

}  // namespace

TagSet ParseTags(const std::string& text, const std::string& file, Warnings* warnings) {
  const nlohmann::json doc = ParseJson(text, file);
  const JsonField top(doc, file);
  top.ExpectObject();
  TagSet set;
  if (auto family = top.Optional("family")) {
    set.family = family->String();
    const auto& known = KnownTagFamilies();
    if (std::find(known.begin(), known.end(), set.family) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      family->Error("unknown tag family '" + set.family + "'; expected one of " + list);
    }
  }
  if (auto paper = top.Optional("paper_albedo")) {
    PaperAlbedo albedo;
    albedo.white = (*paper)["white"].Number();
    albedo.black = (*paper)["black"].Number();
    if (!(albedo.white > 0 && albedo.white <= 1)) (*paper)["white"].Fail("a reflectance in (0, 1]");
    if (!(albedo.black >= 0 && albedo.black < albedo.white))
      (*paper)["black"].Fail("a reflectance in [0, white)");
    set.paper_albedo = albedo;
  }
  const JsonField tags = top["tags"];
  std::set<int> ids;
  for (size_t i = 0, n = tags.ArraySize(); i < n; ++i) {
    const JsonField t = tags[i];
    Tag tag;
    tag.id = t["id"].NonNegativeInteger();
    if (!ids.insert(tag.id).second) t["id"].Error("tag id " + std::to_string(tag.id) + " is listed twice");
    tag.size = t["size"].PositiveNumber();
    const JsonField corners = t["corners"];
    if (corners.ArraySize() != 4) corners.Fail("4 corners of 3 numbers each");
    for (int c = 0; c < 4; ++c) tag.corners[c] = Vector3(corners[c]);
    // A square of edge `size`: four edges of `size`, diagonals of size*sqrt(2).
    double worst = 0;
    for (int c = 0; c < 4; ++c) {
      worst = std::max(worst, std::abs((tag.corners[(c + 1) % 4] - tag.corners[c]).norm() / tag.size - 1));
    }
    for (int c = 0; c < 2; ++c)
      worst = std::max(
          worst, std::abs((tag.corners[c + 2] - tag.corners[c]).norm() / (tag.size * std::sqrt(2.0)) - 1));
    if (worst > kTagShapeTolerance)
      warnings->push_back({file, AtField(corners.path()),
                           "the corners are not a square of edge 'size' (" + std::to_string(tag.size) +
                               " m): off by up to " + std::to_string(100 * worst) + "%"});
    set.tags.push_back(tag);
  }
  return set;
}

Rigid3d ParsePose(const JsonField& pose) {
  pose.ExpectObject();
  const JsonField R = pose["R"];
  if (R.ArraySize() != 3) R.Fail("a 3x3 rotation matrix (3 rows of 3 numbers)");
  Rigid3d out;
  for (int r = 0; r < 3; ++r) {
    const auto row = R[r].Numbers<3>();
    for (int c = 0; c < 3; ++c) out.R(r, c) = row[c];
  }
  if (!IsRotation(out.R, 1e-6))
    R.Error("not a rotation matrix: R^T R must be the identity and det R = +1 (within 1e-6)");
  out.t = Vector3(pose["t"]);
  return out;
}

Camera ParseIntrinsics(const JsonField& top) {
  top.ExpectObject();
  Camera c;
  c.width = top["width"].Integer();
  if (c.width <= 0 || c.width > 65536) top["width"].Fail("a width from 1 to 65536 pixels");
  c.height = top["height"].Integer();
  if (c.height <= 0 || c.height > 65536) top["height"].Fail("a height from 1 to 65536 pixels");
  c.fx = top["fx"].PositiveNumber();
  c.fy = top["fy"].PositiveNumber();
  c.cx = top["cx"].Number();
  c.cy = top["cy"].Number();
  // A field of view from about 0.1 to 179.9 degrees, the principal point
  // within the image's width (height) of it.
  for (const auto& [name, f, side] : {std::tuple{"fx", c.fx, c.width}, std::tuple{"fy", c.fy, c.height}})
    if (!(f >= side / 1000.0 && f <= side * 1000.0))
      top[name].Fail("a focal length from 1/1000 to 1000 times the image's side, in pixels");
  if (!(c.cx >= -c.width && c.cx <= 2.0 * c.width))
    top["cx"].Fail("a principal point within a width of the image");
  if (!(c.cy >= -c.height && c.cy <= 2.0 * c.height))
    top["cy"].Fail("a principal point within a height of the image");
  if (auto d = top.Optional("distortion")) {
    const size_t n = d->ArraySize();
    if (n != 0 && n != 4 && n != 5) d->Fail("[k1, k2, p1, p2, k3] (5 numbers, or 4 with k3 = 0)");
    for (size_t i = 0; i < n; ++i) c.distortion[i] = (*d)[i].Number();
  }
  return c;
}

nlohmann::json IntrinsicsJson(const Camera& c) {
  return {{"width", c.width}, {"height", c.height},        {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx},
          {"cy", c.cy},       {"distortion", c.distortion}};
}

nlohmann::json PoseJson(const Rigid3d& pose) {
  nlohmann::json R = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) R.push_back({pose.R(r, 0), pose.R(r, 1), pose.R(r, 2)});
  return {{"R", R}, {"t", {pose.t.x(), pose.t.y(), pose.t.z()}}};
}

CameraFile ParseCamera(const std::string& text, const std::string& file) {
  const nlohmann::json doc = ParseJson(text, file);
  const JsonField top(doc, file);
  CameraFile out;
  out.camera = ParseIntrinsics(top);
  if (auto pose = top.Optional("cam_from_world")) out.cam_from_world = ParsePose(*pose);
  return out;
}

std::map<std::string, std::vector<std::string>> ParseGroups(const std::string& text, const std::string& file,
                                                            const Scene& scene) {
  const nlohmann::json doc = ParseJson(text, file);
  const JsonField top(doc, file);
  const JsonField groups = top["groups"];
  groups.ExpectObject();
  std::map<std::string, std::vector<std::string>> out;
  for (const auto& [name, members] : groups.value().items()) {
    const JsonField list = groups[name];
    std::vector<std::string>& names = out[name];
    for (size_t i = 0, n = list.ArraySize(); i < n; ++i) {
      const std::string member = list[i].String();
      if (!scene.FindObject(member)) list[i].Error("no object named '" + member + "' in scene.obj");
      names.push_back(member);
    }
  }
  return out;
}

std::vector<Frame> ParseFrames(const std::string& text, const std::string& file, const fs::path& bundle_root,
                               int* bundle_version) {
  const nlohmann::json doc = ParseJson(text, file);
  const JsonField top(doc, file);
  top.ExpectObject();
  int version = kBundleVersion;
  if (auto v = top.Optional("bundle_version")) {
    version = v->Integer();
    if (version < 1) v->Fail("a bundle version >= 1");
    if (version > kBundleVersion)
      v->Error("bundle_version " + std::to_string(version) + " is newer than this lumiere reads (" +
               std::to_string(kBundleVersion) + "); upgrade lumiere");
  }
  if (bundle_version) *bundle_version = version;
  const JsonField frames = top["frames"];
  std::vector<Frame> out;
  std::map<std::string, std::shared_ptr<const Response>> responses;
  for (size_t i = 0, n = frames.ArraySize(); i < n; ++i) {
    const JsonField f = frames[i];
    Frame frame;
    frame.file = f["file"].String();
    const auto path = ResolveInside(bundle_root, frame.file);
    if (!path)
      f["file"].Error("the path '" + frame.file +
                      "' leaves the bundle folder; frame paths must be relative and stay inside it");
    frame.path = *path;
    const std::string response = f["response"].String();
    if (auto it = responses.find(response); it != responses.end()) {
      frame.response = it->second;
    } else {
      std::unique_ptr<Response> analytic;
      try {
        analytic = MakeAnalyticResponse(response);
      } catch (const std::invalid_argument& e) {
        f["response"].Error(e.what());
      }
      if (analytic) {
        frame.response = std::move(analytic);
      } else {
        const auto response_path = ResolveInside(bundle_root, response);
        if (!response_path)
          f["response"].Error(
              "'" + response +
              "' is not linear, srgb or gamma:G, and as a response file it leaves the bundle folder");
        if (!fs::exists(*response_path))
          f["response"].Error(
              "'" + response +
              "' is not linear, srgb or gamma:G, nor a response file in the bundle (not found)");
        const std::string shown = Shown(bundle_root, response);
        const nlohmann::json table = ReadJsonFile(response_path->string(), shown);
        frame.response = std::make_shared<TableResponse>(JsonField(table, shown), response);
      }
      responses[response] = frame.response;
    }
    if (auto scale = f.Optional("exposure_scale")) {
      frame.exposure_scale = scale->PositiveNumber();
      if (*frame.exposure_scale < kMinExposureScale || *frame.exposure_scale > kMaxExposureScale)
        scale->Fail("an exposure scale in [" + Significant(kMinExposureScale, 3) + ", " +
                    Significant(kMaxExposureScale, 3) + "] (linear pixel value per unit of Ke)");
    }
    frame.shot = int(i);  // absent shot id: a shot of its own
    if (auto shot = f.Optional("shot")) frame.shot = shot->Integer();
    if (auto t = f.Optional("exposure_time_s")) frame.exposure_time_s = t->PositiveNumber();
    if (auto g = f.Optional("analog_gain")) frame.analog_gain = g->PositiveNumber();
    if (auto ts = f.Optional("timestamp")) {
      if (ts->value().is_string())
        frame.timestamp = ts->String();
      else
        frame.timestamp = std::to_string(ts->Number());
    }
    if (auto d = f.Optional("device")) frame.device = d->String();
    if (auto b = f.Optional("black_level")) {
      frame.black_level = b->Number();
      if (*frame.black_level < 0 || *frame.black_level >= 1) b->Fail("a linear black level in [0, 1)");
    }
    if (auto ff = f.Optional("flat_field")) {
      frame.flat_field = ff->String();
      const auto flat = ResolveInside(bundle_root, *frame.flat_field);
      if (!flat) ff->Error("the path '" + *frame.flat_field + "' leaves the bundle folder");
      if (!fs::exists(*flat))
        ff->Error("flat-field image '" + *frame.flat_field + "' not found in the bundle");
      frame.flat_field_path = *flat;
    }
    out.push_back(std::move(frame));
  }
  return out;
}

std::optional<std::string> ImplausiblePose(const Scene& scene, const Rigid3d& cam_from_world) {
  const Eigen::AlignedBox3d bounds = scene.Bounds();
  const double extent =
      std::max(bounds.sizes().maxCoeff(), 1.0);  // a small sample may be shot from metres away
  const double distance = (cam_from_world.SourceOriginInTarget() - bounds.center()).norm();
  if (std::isfinite(distance) && distance <= kMaxCameraDistance * extent) return std::nullopt;
  std::ostringstream why;
  why << "the camera is " << distance << " m from the model's centre, more than " << kMaxCameraDistance
      << " times its extent (" << extent << " m): the pose, or the model's units, are wrong";
  return why.str();
}

std::optional<FieldProblem> ImplausibleExposure(const Scene& scene, const std::vector<Frame>& frames) {
  const Material* brightest = nullptr;
  for (const Material& m : scene.materials)
    if (!m.ke_unknown && m.Ke.maxCoeff() > 0 && (!brightest || m.Ke.maxCoeff() > brightest->Ke.maxCoeff()))
      brightest = &m;
  if (!brightest) return std::nullopt;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (!frames[i].exposure_scale) continue;
    const double pixel = brightest->Ke.maxCoeff() * *frames[i].exposure_scale;
    if (pixel >= kMinEmitterPixel && pixel <= kMaxEmitterPixel) continue;
    return FieldProblem{
        "frames[" + std::to_string(i) + "].exposure_scale",
        "the brightest emitter (material '" + brightest->name + "', Ke " +
            Significant(brightest->Ke.maxCoeff(), 3) + ") would have a linear pixel value of " +
            Significant(pixel, 3) + ", outside the plausible [" + Significant(kMinEmitterPixel, 3) + ", " +
            Significant(kMaxEmitterPixel, 3) + "]: exposure_scale or Ke (in the MTL file) is wrong"};
  }
  return std::nullopt;
}

std::string FramesJsonText(const std::vector<FrameRecord>& frames) {
  nlohmann::json list = nlohmann::json::array();
  for (const FrameRecord& f : frames) {
    nlohmann::json j = {{"file", f.file},
                        {"response", f.response},
                        {"shot", f.shot},
                        {"timestamp", f.timestamp_s},
                        {"device", f.device}};
    j["exposure_scale"] = f.exposure_scale ? nlohmann::json(*f.exposure_scale) : nlohmann::json(nullptr);
    if (f.exposure_time_s) j["exposure_time_s"] = *f.exposure_time_s;
    if (f.analog_gain) j["analog_gain"] = *f.analog_gain;
    list.push_back(j);
  }
  return ToJsonText(nlohmann::json{{"bundle_version", 1}, {"frames", list}}, 1) + "\n";
}

std::optional<std::string> ScaleWarning(double extent) {
  auto plausible = [](double e) { return e >= kMinPlausibleExtent && e <= kMaxPlausibleExtent; };
  auto metres = [](double e) { return std::to_string(e) + " m"; };
  if (plausible(extent)) return std::nullopt;
  std::string message =
      "the model spans " + metres(extent) + ", outside the 0.1-100 m a room or an object in it spans";
  // Every unit mistake that would put the model in range, most likely first.
  std::vector<std::string> candidates;
  if (extent > kMaxPlausibleExtent) {
    if (plausible(extent / 1000)) candidates.push_back("millimetres (" + metres(extent / 1000) + " if so)");
    if (plausible(extent / 100)) candidates.push_back("centimetres (" + metres(extent / 100) + " if so)");
    if (plausible(extent * 0.0254)) candidates.push_back("inches (" + metres(extent * 0.0254) + " if so)");
  } else if (plausible(extent * 1000)) {
    candidates.push_back("kilometres");
  }
  for (size_t i = 0; i < candidates.size(); ++i)
    message += (i == 0 ? "; it is probably in " : " or ") + candidates[i];
  message += "; scene.obj must be in metres";
  return message;
}

fs::path SceneFile(const fs::path& root) {
  std::vector<std::string> found;
  for (const char* name : kSceneFiles) {
    std::error_code ec;
    if (fs::exists(root / name, ec)) found.push_back(name);
  }
  if (found.size() > 1)
    throw InputError(Shown(root, found[0]), "",
                     "a bundle holds one scene file, and this one has " + std::to_string(found.size()) +
                         " (" + found[0] + " and " + found[1] + "): remove all but one");
  return root / (found.empty() ? "scene.obj" : found[0]);  // none: "scene.obj: file not found"
}

Scene LoadSceneFile(const fs::path& file, const std::string& shown_dir, Warnings* warnings) {
  const std::string shown = shown_dir + "/" + file.filename().string();
  const bool obj = file.extension() == ".obj";
  Scene scene = obj ? LoadScene(file, shown_dir, warnings) : ReadAssimpScene(file, shown, warnings);
  if (scene.objects.empty()) throw InputError(shown, "", "no object with a face: the scene is empty");
  const std::string unit = obj ? "line" : "face";  // other formats' faces are counted in their object
  for (const OrientationRepair& r : RepairOrientation(&scene)) {
    const Object& o = scene.objects[r.object];
    std::string lines;
    for (size_t i = 0; i < r.lines.size() && i < 20; ++i)
      lines += (i ? ", " : "") + std::to_string(r.lines[i]);
    if (r.lines.size() > 20) lines += " and " + std::to_string(r.lines.size() - 20) + " more";
    warnings->push_back({shown, o.line ? AtLine(o.line) : "",
                         "object '" + o.name + "': " + std::to_string(r.lines.size()) + " of its " +
                             std::to_string(o.polygons.size()) + " faces wound the other way, turned " +
                             r.rule + " (" + unit + (r.lines.size() > 1 ? "s " : " ") + lines + ")"});
  }
  scene.triangles_read = MergeCoplanar(&scene).triangles_before;
  if (auto w = ScaleWarning(scene.Bounds().sizes().maxCoeff())) warnings->push_back({shown, "", *w});
  return scene;
}

Bundle LoadSceneFolder(const fs::path& root, const std::string& shown_dir) {
  std::error_code ec;
  if (!fs::exists(root, ec)) throw InputError(shown_dir, "", "bundle folder not found");
  if (!fs::is_directory(root, ec)) throw InputError(shown_dir, "", "expected a bundle folder, found a file");
  Bundle b;
  b.root = root;

  const fs::path scene_file = SceneFile(root);
  b.scene_file = scene_file.filename().string();
  b.scene = LoadSceneFile(scene_file, shown_dir, &b.warnings);

  if (fs::exists(root / "groups.json")) {
    const std::string shown = shown_dir + "/groups.json";
    b.groups = ParseGroups(ReadTextFile(root / "groups.json", shown), shown, b.scene);
  }
  if (fs::exists(root / "tags.json")) {
    const std::string shown = shown_dir + "/tags.json";
    b.tags = ParseTags(ReadTextFile(root / "tags.json", shown), shown, &b.warnings);
  }
  if (fs::exists(root / "camera.json")) {
    const std::string shown = shown_dir + "/camera.json";
    b.camera = ParseCamera(ReadTextFile(root / "camera.json", shown), shown);
    if (b.camera->cam_from_world)
      if (auto why = ImplausiblePose(b.scene, *b.camera->cam_from_world))
        throw InputError(shown, AtField("cam_from_world.t"), *why);
  }
  return b;
}

Bundle LoadBundle(const fs::path& root, const BundleOptions& options) {
  Bundle b = LoadSceneFolder(root, ShownDir(root));
  const std::string frames_shown = Shown(root, "frames.json");
  b.frames =
      ParseFrames(ReadTextFile(root / "frames.json", frames_shown), frames_shown, root, &b.bundle_version);

  if (auto problem = ImplausibleExposure(b.scene, b.frames))
    throw InputError(frames_shown, AtField(problem->field), problem->why);

  if (b.frames.empty() && !b.KnownPose())
    throw InputError(frames_shown, AtField("frames"),
                     "no frames: an empty list is allowed only in a render-only bundle, whose "
                     "camera.json holds cam_from_world");
  if ((!b.tags || b.tags->tags.empty()) && !b.KnownPose())
    b.warnings.push_back(
        {Shown(root, "tags.json"), "",
         "no tags and no known pose (camera.json cam_from_world): the camera cannot be registered"});

  if (options.check_images) {
    std::map<int, std::pair<int, int>> shot_size;
    for (size_t i = 0; i < b.frames.size(); ++i) {
      Frame& f = b.frames[i];
      const std::string shown = Shown(root, f.file);
      f.header = ReadImageHeader(f.path, shown);
      const std::string where = AtField("frames[" + std::to_string(i) + "].file");
      if (b.camera &&
          (f.header.width != b.camera->camera.width || f.header.height != b.camera->camera.height))
        throw InputError(shown, "",
                         "the image is " + std::to_string(f.header.width) + "x" +
                             std::to_string(f.header.height) + " but camera.json says " +
                             std::to_string(b.camera->camera.width) + "x" +
                             std::to_string(b.camera->camera.height) + " (fields 'width', 'height')");
      if (i > 0 &&
          (f.header.width != b.frames[0].header.width || f.header.height != b.frames[0].header.height))
        throw InputError(
            frames_shown, where,
            "'" + f.file + "' is " + std::to_string(f.header.width) + "x" + std::to_string(f.header.height) +
                " but the first frame is " + std::to_string(b.frames[0].header.width) + "x" +
                std::to_string(b.frames[0].header.height) + "; all frames must be the same view");
      if (const int bits = f.response->Bits(); bits > 0 && (f.header.is_float || f.header.bits != bits))
        throw InputError(frames_shown, AtField("frames[" + std::to_string(i) + "].response"),
                         "the response table is for " + std::to_string(bits) + "-bit codes but '" + f.file +
                             "' has " +
                             (f.header.is_float ? std::string("float pixels")
                                                : std::to_string(f.header.bits) + "-bit codes"));
    }
  }
  return b;
}

namespace {

// The noise of `image` (all channels): the MAD estimate from horizontal
// neighbours' differences, on at most about a million of them.
double NoiseSigma(const Image& image) {
  std::vector<float> d;
  const size_t n = size_t(image.width) * image.height;
  const size_t step = std::max<size_t>(1, n / 1000000);
  for (size_t i = 0; i + 1 < n; i += step) {
    if ((i + 1) % size_t(image.width) == 0) continue;  // the row's last pixel
    for (int c = 0; c < 3; ++c)
      d.push_back(std::abs(image.pixels[(i + 1) * 3 + c] - image.pixels[i * 3 + c]));
  }
  return MadSigma(&d, std::sqrt(2.0));
}

}  // namespace

void MaskUnusable(double black, RadianceImage* out) {
  Image& image = out->radiance;
  out->saturated.resize(size_t(image.width) * image.height, 0);
  auto mask = [&](size_t i, size_t* count) {
    for (int c = 0; c < 3; ++c) image.pixels[i * 3 + c] = 0.f;
    out->saturated[i] = 1;
    ++*count;
  };
  for (size_t i = 0, n = out->saturated.size(); i < n; ++i) {
    const float* v = &image.pixels[i * 3];
    if (!std::isfinite(v[0]) || !std::isfinite(v[1]) || !std::isfinite(v[2])) mask(i, &out->non_finite);
  }
  const double floor = -(kNegativeSigmas * NoiseSigma(image) + black);
  for (size_t i = 0, n = out->saturated.size(); i < n; ++i) {
    const float* v = &image.pixels[i * 3];
    if (std::min({v[0], v[1], v[2]}) < floor) mask(i, &out->negative);
  }
}

RadianceImage LoadRadiance(const Bundle& bundle, const Frame& frame, Image* values, ImageHeader* header_out) {
  RadianceImage out;
  ImageHeader header;
  Image image = ReadImageRgb(frame.path, Shown(bundle.root, frame.file), &header);
  if (values) *values = image;
  if (header_out) *header_out = header;
  const Response& response = *frame.response;
  out.scale_known = frame.exposure_scale.has_value();
  const double inverse_scale = out.scale_known ? 1.0 / *frame.exposure_scale : 1.0;
  Image flat;
  if (frame.flat_field) {
    const std::string shown = Shown(bundle.root, *frame.flat_field);
    flat = ReadImageRgb(frame.flat_field_path, shown);
    if (flat.width != image.width || flat.height != image.height)
      throw InputError(shown, "",
                       "the flat field is " + std::to_string(flat.width) + "x" + std::to_string(flat.height) +
                           "; " + frame.file + " is " + std::to_string(image.width) + "x" +
                           std::to_string(image.height));
    for (float g : flat.pixels)
      if (!(g > 0.01f) || !std::isfinite(g))
        throw InputError(shown, "",
                         "a flat field holds relative sensitivities: every value must be over 0.01");
  }
  const double black = frame.black_level.value_or(0.0);
  out.saturated.assign(size_t(image.width) * image.height, 0);
  for (size_t i = 0, n = out.saturated.size(); i < n; ++i) {
    bool saturated = false;
    for (int c = 0; c < 3; ++c) {
      float& v = image.pixels[i * 3 + c];
      // Float (EXR) frames carry no code ceiling: they do not saturate here.
      if (!header.is_float && response.Saturated(v)) saturated = true;
      double linear = response.ToLinear(v, c) - black;
      if (!flat.pixels.empty()) linear /= flat.pixels[i * 3 + c];
      v = float(linear * inverse_scale);
    }
    out.saturated[i] = saturated;
  }
  out.radiance = std::move(image);
  MaskUnusable(black * inverse_scale, &out);
  return out;
}

}  // namespace lumiere
