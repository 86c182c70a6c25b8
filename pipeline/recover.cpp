// The recovery pipeline's stages, in order: load the bundle, register, read
// the photo (and what it says before any model), plan for a budget, build
// the forward model, recover the materials, check each verdict, write the
// outputs. Each stage hands a typed result to the next.
#include "pipeline/recover.h"

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>

#include "calib/bracket.h"
#include "calib/photometric.h"
#include "core/base/format.h"
#include "core/base/json_field.h"
#include "core/base/output_folder.h"
#include "core/base/relative_error.h"
#include "core/base/seconds.h"
#include "core/base/text_file.h"
#include "core/checks/usable_mask.h"
#include "core/inverse/specular.h"
#include "core/io/display.h"
#include "core/render/index_map.h"
#include "pipeline/recover_stages.h"
#include "pipeline/stopwatch.h"

namespace lumiere {
namespace {

// `--budget`: the forward model's share of what is left after registration,
// and the writing's seconds per pixel (reserved first). Measured at the
// defaults on a quiet machine: recovery takes 1.4 (room_diffuse) to 5.1
// (room_ladder) times the forward model, and its cost falls with the same
// settings (elements, samples, passes), so the forward model gets 1 / (1 +
// 5) of the time, the costlier room's ratio (a simple room spends less than
// it was given; docs/budget.md). Writing takes 1.3-2.5 us a
// pixel (640 x 480 and 1280 x 960).
constexpr double kForwardShare = 1.0 / 6;
constexpr double kWriteSecondsPerPixel = 2e-6;

// The spec's relative L1 error over the pixels flagged in `usable`.
double RelativeError(const Image& photo, const Image& synthetic, const std::vector<uint8_t>& usable) {
  RelativeL1 error;
  for (size_t i = 0; i < usable.size(); ++i)
    if (usable[i])
      for (int c = 0; c < 3; ++c) error.Add(photo.pixels[3 * i + c], synthetic.pixels[3 * i + c]);
  return error.Value();
}

// The frame whose radiance is measured: the most faithful of the detection
// frame's shot (a float frame if there is one), never two of one shot.
size_t RadianceFrame(const Bundle& bundle, size_t detection_frame) {
  const int shot = bundle.frames[detection_frame].shot;
  for (size_t i = 0; i < bundle.frames.size(); ++i)
    if (bundle.frames[i].shot == shot && bundle.frames[i].header.is_float) return i;
  return detection_frame;
}

// The photo in radiance (a merged bracket, or one frame), its noise, its
// edges against the model's, and what fixes its photometric scale.
PhotoStage ReadPhoto(const Bundle& bundle, const BundleRegistration& reg, bool single_frame) {
  PhotoStage s;
  s.frame = RadianceFrame(bundle, reg.frame);
  std::optional<RadianceImage> merged;
  if (!single_frame) merged = MergedRadiance(bundle, &s.bracket_used);
  s.merged = merged.has_value();
  Image frame_values;  // the frame's codes, for the noise check (core/checks/radiometric_check.h)
  s.photo =
      merged ? std::move(*merged) : LoadRadiance(bundle, bundle.frames[s.frame], &frame_values, &s.header);
  // In a JPEG's blocks that hold a clipped pixel, the pixels near the
  // ceiling may be clipped too (core/checks/usable_mask.h): not measured on.
  s.clipped = s.CodedInBlocks()
                  ? ClippedBlocks(s.photo.saturated, frame_values,
                                  bundle.frames[s.frame].response->SaturationLevel(), kJpegBlock)
                  : s.photo.saturated;
  std::vector<uint8_t> paper_colour;  // only a JPEG's checks need it
  s.tag_paper = TagPaperReference(bundle, reg, s.clipped, s.CodedInBlocks() ? &paper_colour : nullptr);
  // What the paper's checks measure: in a JPEG, only its whole coding blocks
  // of one cell colour (calib/photometric.h).
  s.checked_paper = s.CodedInBlocks()
                        ? PaperInWholeBlocks(s.tag_paper, paper_colour, reg.index_map, kJpegBlock)
                        : s.tag_paper;
  if (s.CodedInBlocks()) s.coding = ReadJpegCoding(bundle.frames[s.frame].path, bundle.frames[s.frame].file);
  // What noise through the response curve does to each object's mean (a
  // merged bracket has no one frame of codes: not measured there).
  if (!s.merged)
    s.noise = MeasureNoiseBias(frame_values, s.header, *bundle.frames[s.frame].response,
                               bundle.frames[s.frame].black_level.value_or(0.0), reg.index_map,
                               reg.mask.usable, s.clipped, bundle.scene.objects.size(), s.checked_paper);
  // Where the photo's edges are against the model's (core/checks/edge_alignment.h).
  s.edges = MeasureEdgeAlignment(s.photo.radiance, reg.index_map);
  s.edges_off = s.edges.measured && s.edges.Offset() > reg.mask_radius;
  // Without exposure_scale, the tags' paper of known albedo fixes it.
  if (!s.photo.scale_known) {
    s.reference = s.tag_paper;
    std::string no_emitter;
    if (s.reference.pixels.empty()) s.reference = EmitterReference(bundle, reg, s.clipped, &no_emitter);
    if (s.reference.pixels.empty())
      throw std::runtime_error("frames.json gives no exposure_scale for " + bundle.frames[s.frame].file +
                               ", and neither the tags' paper nor an emitter can give it (" + no_emitter +
                               "): lumiere needs exposure_scale, tags with paper_albedo in tags.json seen "
                               "unsaturated, or an unsaturated "
                               "visible emitter of known Ke");
  }
  return s;
}

// `--budget`: what is left after registration goes a sixth to the forward
// model, the rest to recovery (core/render/budget.h, docs/budget.md). A
// plan, not a deadline: nothing is cut short. The plan's settings are
// applied to `settings`.
BudgetStage PlanForBudget(const Bundle& bundle, const BundleRegistration& reg, double left,
                          RecoverRequest* settings, ProgressSink& sink) {
  BudgetStage b;
  const TagSet* tags = bundle.tags ? &*bundle.tags : nullptr;
  b.plan = PlanBudget(bundle.scene, tags, reg.registration.camera, reg.registration.cam_from_world,
                      settings->forward.radiosity, settings->forward.radiosity.mesh.element_size,
                      kForwardShare * std::max(left, 0.0));
  const BudgetPlan& plan = *b.plan;
  settings->forward.radiosity.mesh.element_size = plan.element_size;
  settings->forward.synthetic.emitter_samples = plan.setting.emitter_samples;
  settings->ladder.specular.emitter_samples = plan.setting.glossy_samples;
  settings->recovery.max_iterations =
      std::min(settings->recovery.max_iterations, plan.setting.max_iterations);
  settings->ladder.max_climb_pixels = plan.setting.climb_pixels;
  b.json = {{"seconds", settings->budget},
            {"element_size_m", plan.element_size},
            {"elements", plan.elements},
            {"emitter_samples", plan.setting.emitter_samples},
            {"glossy_samples", plan.setting.glossy_samples},
            {"max_iterations", settings->recovery.max_iterations},
            {"climb_pixels", plan.setting.climb_pixels},
            {"predicted_forward_s", plan.predicted_forward_s},
            {"forward_share_s", kForwardShare * std::max(left, 0.0)},
            {"fits", plan.fits},
            {"pilot_s", plan.pilot_s}};
  std::ostringstream line;
  line << "budget " << settings->budget << " s: elements " << plan.element_size << " m (" << plan.elements
       << "), " << plan.setting.emitter_samples * plan.setting.emitter_samples << " shadow rays, "
       << plan.setting.glossy_samples * plan.setting.glossy_samples << " glossy samples; forward model "
       << "predicted " << plan.predicted_forward_s << " s";
  sink.Note(line.str());
  if (!plan.fits)
    sink.Note(
        "warning: even the coarsest setting is predicted over the budget's share for the forward model");
  return b;
}

// The pixels recovery fits: in the mask, unclipped, on the object the
// model puts there; a JPEG's blocks that an edge crosses hold the coding's
// error and are dropped (core/checks/usable_mask.h). Returns the count dropped.
size_t UsablePixels(const BundleRegistration& reg, const PhotoStage& photo, const ForwardModel& forward,
                    size_t min_pixels, std::vector<uint8_t>* usable) {
  usable->assign(reg.mask.usable.size(), 0);
  for (size_t i = 0; i < usable->size(); ++i)
    (*usable)[i] = reg.mask.usable[i] && !photo.clipped[i] && reg.index_map.ids[i] >= 1 &&
                   int(reg.index_map.ids[i]) - 1 == forward.pixels().object[i];
  if (photo.CodedInBlocks()) return DropCompressionBlocks(reg.index_map, kJpegBlock, min_pixels, usable);
  return 0;
}

// A saturated pixel bounds the radiance from below. Where an object left on
// the diffuse rung is predicted under the clipped value by more than its
// threshold, the photo shows light that rung cannot explain, on pixels that
// cannot be fitted: a clipped highlight (docs/ladder.md, "Highlights
// clipped in every frame"). Compared in the pixel's brightest channel (the
// clipped one; the others are measurements, not bounds), on the mask's
// pixels off the contours. Counted apart (`highlight`, whatever the
// threshold): the saturated pixels whose mirror direction sees an emitter
// where the photo is more than 1 / kClippedHighlight times the prediction,
// a lamp's reflection.
void ClippedAboveDiffuse(const Bundle& bundle, const BundleRegistration& reg, const PhotoStage& photo,
                         const ForwardModel& forward, const Recovery& result, RecoveryChecks* checks) {
  const DiffuseRecovery& recovery = result.diffuse;
  std::vector<size_t>& above = checks->clipped_above;
  std::vector<size_t>& highlight = checks->clipped_highlight;
  above.assign(bundle.scene.objects.size(), 0);
  highlight.assign(bundle.scene.objects.size(), 0);
  for (size_t i = 0; i < reg.mask.usable.size(); ++i) {
    if (!photo.photo.saturated[i] || !reg.mask.usable[i] || reg.index_map.ids[i] < 1) continue;
    const size_t o = reg.index_map.ids[i] - 1;
    if (int(o) != forward.pixels().object[i] || recovery.objects[o].role != ObjectRole::kDiffuse ||
        result.ladder[o].chosen != 0)
      continue;
    const float* L = &recovery.radiance.pixels[3 * i];
    const int c = int(std::max_element(L, L + 3) - L);
    const float predicted = result.image.pixels[3 * i + c];
    if (predicted < (1 - result.ladder[o].threshold) * L[c]) ++above[o];
    if (predicted < kClippedHighlight * L[c] && MirrorSeesEmitter(forward, i)) ++highlight[o];
  }
}

// The checks of every verdict that need the forward model (docs/stability.md).
RecoveryChecks CheckRecovery(const Bundle& bundle, const BundleRegistration& reg, const PhotoStage& photo,
                             const ForwardModel& forward, const Recovery& result,
                             const PhotometricReference& bias_reference,
                             const PhotometricReference* scale_reference,
                             const DiffuseRecoveryOptions& options) {
  RecoveryChecks c;
  const DiffuseRecovery& recovery = result.diffuse;
  // The tags' paper as a test of the radiometric chain (core/inverse/inverse.h,
  // docs/stability.md); in a JPEG, only on its blocks of one cell colour.
  c.paper = CheckPaper(recovery, bias_reference.emission.empty() ? photo.checked_paper : bias_reference,
                       options.min_pixels);
  c.paper_wrong = c.paper.Error() > options.max_paper_error;
  c.paper_why = "the tags' paper of known albedo comes out wrong in this photo: its black cells at " +
                std::to_string(c.paper.ratio).substr(0, 5) + " x the white cells' scale, an rd error of " +
                std::to_string(c.paper.Error()).substr(0, 5) + " on them, over " +
                std::to_string(options.max_paper_error).substr(0, 5) +
                " (a wrong response curve, a pose off by a pixel or more, or a spoiled image)";
  // The chain's error the paper shows beyond what the noise explains
  // (core/checks/radiometric_check.h). Not on a merged bracket: its paper
  // ratio is the merge's own (room_bracket: 1.39 with every rd within the
  // goal; docs/stability.md), not a measure of one frame's curve.
  c.chain = photo.merged ? CurveCheck{} : CheckCurve(c.paper, photo.noise);
  // Where no paper is seen, or it sets the scale (the exposure unknown),
  // nothing in the photo checks the light of the unobserved objects, whose
  // rd is a guess (the observed mean): how far that guess moves each
  // observed rd, the scale with it where the paper sets it
  // (core/checks/unobserved_light.h). Where the paper fits the unobserved rd
  // (the exposure known), this is not measured, unless the fit stopped at a
  // bound of rd (0, or kPaperFitRdBound, in a channel): no measurement either.
  std::vector<size_t> unobserved;
  for (size_t o = 0; o < recovery.objects.size(); ++o)
    if (recovery.objects[o].role == ObjectRole::kUnobserved) unobserved.push_back(o);
  const bool fitted = !bias_reference.pixels.empty() && !scale_reference;
  const bool at_bound = recovery.unobserved_fit_at_bound;  // set only where the paper fitted them
  c.unobserved = MeasureUnobservedSensitivity(
      forward, recovery, fitted && !at_bound ? std::vector<size_t>{} : unobserved, scale_reference);
  c.unobserved.fit_at_bound = at_bound && c.unobserved.measured;
  ClippedAboveDiffuse(bundle, reg, photo, forward, result, &c);
  return c;
}

// maps/ (the spec's orientation: first row the top): linear EXR, NaN where
// no pixel fell; sRGB PNG, transparent there.
void WriteTextureMaps(const ObjectsJson& objects, const std::filesystem::path& dir) {
  if (!objects.textured.empty()) std::filesystem::create_directories(dir / "maps");
  for (const ObjectsJson::Textured& textured : objects.textured) {
    const TextureMap* map = textured.map.get();
    Image linear(map->width, map->height, 3), png(map->width, map->height, 4);
    for (size_t t = 0; t < map->rd.size(); ++t) {
      const bool seen = map->rd[t].allFinite();
      for (int c = 0; c < 3; ++c) {
        linear.pixels[3 * t + c] = float(map->rd[t][c]);
        png.pixels[4 * t + c] = seen ? float(SrgbEncode(map->rd[t][c])) : 0.0f;
      }
      png.pixels[4 * t + 3] = seen ? 1.0f : 0.0f;
    }
    ImageMetadata metadata = LumiereMetadata("the diffuse reflectance rd (R G B) of object '" +
                                                 textured.name + "', NaN where no pixel saw the texel",
                                             kReflectanceUnits);
    WriteImage(dir / "maps" / (textured.stem + "_rd.exr"), linear, true, metadata);
    WriteImage(dir / "maps" / (textured.stem + "_rd.png"), png);
  }
}

// What the outputs are written from, once the forward model is released.
struct OutputsInput {
  const RecoverRequest& settings;
  const Bundle& bundle;
  const BundleRegistration& reg;
  const PhotoStage& photo;
  const Recovery& result;
  const ObjectsJson& objects;
  const nlohmann::json& materials;
  const std::vector<uint8_t>& usable;
  const std::vector<int>& pixel_object;  // for the report's histograms
  size_t elements = 0;
};

// The report's pictures and plots (report/report.h).
ReportInput ReportOf(const OutputsInput& in, const std::filesystem::path& dir, float range) {
  const DiffuseRecovery& recovery = in.result.diffuse;
  ReportInput report;
  report.bundle = in.settings.bundle;
  report.materials = in.materials;
  report.registration = RegistrationJson(in.bundle, in.reg);
  report.pictures = {
      {"Photo", in.bundle.frames[in.photo.frame].file + ", in radiance, display-scaled", dir / "photo.png"},
      {"Synthetic", "lumiere's re-rendering with the recovered materials, same scale", dir / "synthetic.png"},
      {"Difference", "photo minus synthetic on the usable pixels (colour bar below)", dir / "difference.png"},
      {"Registration", "model edges (cyan), projected (green) and detected (red) tag corners",
       dir / "overlay.png"},
      {"Index map", "the surface each pixel sees, from the registered camera (tags brighter)",
       dir / "index_colour.png"},
      {"Usable pixels", "white: used for fitting (contours thickened, clipped pixels dropped)",
       dir / "mask.png"}};
  for (const ObjectsJson::Textured& t : in.objects.textured)
    report.pictures.push_back({t.name + " rd map",
                               std::to_string(t.map->width) + " x " + std::to_string(t.map->height) +
                                   " texels (maps/" + t.stem + "_rd.png; transparent: not seen)",
                               dir / "maps" / (t.stem + "_rd.png"), true});
  for (size_t o = 0; o < in.bundle.scene.objects.size(); ++o) {
    std::vector<size_t> members;
    for (size_t i = 0; i < in.usable.size(); ++i)
      if (in.usable[i] && in.pixel_object[i] == int(o)) members.push_back(i);
    if (members.size() >= in.settings.recovery.min_pixels)
      report.histograms.push_back(
          MakeHistogram(in.bundle.scene.objects[o].name, recovery.radiance, in.result.image, members));
  }
  report.error_per_iteration = in.result.error_per_iteration;
  report.round_start = in.result.round_start;
  report.object_error_per_iteration = in.objects.histories;
  report.elements = in.elements;
  report.final_error = RelativeError(recovery.radiance, in.result.image, in.usable);
  report.difference_range = range;
  return report;
}

// Every output, staged and put in place as a whole (core/base/text_file.h).
void WriteOutputs(const OutputsInput& in, Stopwatch& clock) {
  const DiffuseRecovery& recovery = in.result.diffuse;
  StagedDir out(in.settings.out);
  const auto& dir = out.path();
  WriteFileAtomic(dir / "materials.json", ToJsonText(in.materials, 1) + "\n");
  const Frame& frame = in.bundle.frames[in.photo.frame];
  auto radiance = [&](const std::string& quantity) {
    ImageMetadata m = LumiereMetadata(quantity, kRadianceUnits);
    m.insert(m.end(), {{"lumiere:frame", frame.file}, {"lumiere:shot", std::to_string(frame.shot)}});
    const nlohmann::json& scale = in.materials["lumiere"]["photometric_scale"];
    if (scale.contains("exposure_scale") && scale["exposure_scale"].is_number())
      m.push_back({"lumiere:exposure_scale", Significant(scale["exposure_scale"].get<double>(), 9)});
    if (scale.contains("source") && scale["source"].is_string())
      m.push_back({"lumiere:exposure_scale_source", scale["source"].get<std::string>()});
    return m;
  };
  WriteImage(dir / "synthetic.exr", in.result.image, false,
             radiance("the photo re-rendered with the recovered materials (R G B), on its pixel grid"));
  WriteTextureMaps(in.objects, dir);
  Image difference = recovery.radiance;
  for (size_t i = 0; i < difference.pixels.size(); ++i) difference.pixels[i] -= in.result.image.pixels[i];
  WriteImage(dir / "difference.exr", difference, false, radiance("the photo minus synthetic.exr (R G B)"));
  for (size_t i = 0; i < in.usable.size(); ++i)  // the report's picture shows the usable pixels only
    if (!in.usable[i])
      difference.pixels[3 * i] = difference.pixels[3 * i + 1] = difference.pixels[3 * i + 2] = 0;
  WriteRegistration(in.bundle, in.reg, dir);
  // The report's pictures, the photo and the synthetic image at one display scale.
  const float scale = DisplayScale(recovery.radiance);
  WriteImage(dir / "photo.png", ToDisplay(recovery.radiance, scale));
  WriteImage(dir / "synthetic.png", ToDisplay(in.result.image, scale));
  const float range = 0.1f / scale;  // +/- 10% of the display's white
  WriteImage(dir / "difference.png", Diverging(difference, range));
  WriteImage(dir / "index_colour.png",
             IndexPicture(in.reg.index_map.ids, in.reg.index_map.width, in.reg.index_map.height));
  ReportInput report = ReportOf(in, dir, range);
  clock.Lap("write_outputs", "write outputs");
  report.stages = clock.stages();
  WriteReport(dir / "report.html", report);
  out.Commit();
}

// The ladder's plan under a budget, for materials.json and the terminal.
void LadderBudget(const Recovery& result, double seconds, BudgetStage* budget, ProgressSink& sink) {
  if (result.plan.glossy_samples <= 0) return;
  budget->json["ladder"] = {{"seconds", seconds},
                            {"available_s", result.plan.available_s},
                            {"glossy_samples", result.plan.glossy_samples},
                            {"predicted_s", result.plan.predicted_s},
                            {"fits", result.plan.fits},
                            {"pilot_s", result.plan.pilot_s},
                            {"skipped", result.plan.skipped}};
  std::ostringstream line;
  line << "budget: the ladder at " << result.plan.glossy_samples * result.plan.glossy_samples
       << " glossy samples, predicted " << result.plan.predicted_s << " s of " << result.plan.available_s
       << " s left";
  sink.Note(line.str());
  for (const std::string& s : result.plan.skipped) sink.Note("budget: skipped " + s);
}

}  // namespace

namespace {

// What the cache is keyed by (RecoverCache): the bytes of every file of the
// bundle but its frames, frames.json, camera.json and outputs, and the
// element size.
std::string CacheKey(const Bundle& bundle, double element_size) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(bundle.root); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() && (name == "frames" || name == "out" || name.rfind(".", 0) == 0)) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && name != "frames.json" && name != "camera.json" && name != kOutputMarker)
      files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  std::string key = Printf(element_size, "%.17g");
  for (const fs::path& f : files) {
    const std::string bytes = ReadTextFile(f, f.string());
    key.append("\n").append(fs::relative(f, bundle.root).string());
    key.append(" ").append(std::to_string(bytes.size()));
    key.append(" ").append(std::to_string(std::hash<std::string>{}(bytes)));
  }
  return key;
}

bool SameCamera(const Camera& a, const Camera& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy && a.cx == b.cx &&
         a.cy == b.cy && a.distortion == b.distortion;
}

// The forward model of the registered view, from the cache where it can.
std::unique_ptr<const ForwardModel> ForwardFor(const Bundle& bundle, const Registration& r,
                                               const RecoverRequest& settings, bool budget_plan,
                                               const Progress& progress, bool* reused_geometry,
                                               bool* reused_pixels) {
  const TagSet* tags = bundle.tags ? &*bundle.tags : nullptr;
  RecoverCache* cache = budget_plan ? nullptr : settings.cache;
  if (!cache)
    return std::make_unique<const ForwardModel>(bundle.scene, tags, r.camera, r.cam_from_world,
                                                settings.forward, progress);
  const std::string key = CacheKey(bundle, settings.forward.radiosity.mesh.element_size);
  std::optional<RecoverCache::Entry>& last = cache->last;
  if (last && last->key != key) last.reset();
  std::shared_ptr<const PixelGeometry> pixels;
  if (last && SameCamera(last->camera, r.camera)) {
    const double rotation =
        Eigen::AngleAxisd(last->cam_from_world.R.transpose() * r.cam_from_world.R).angle() * 180 / M_PI;
    const double moved =
        (last->cam_from_world.SourceOriginInTarget() - r.cam_from_world.SourceOriginInTarget()).norm();
    if (rotation <= last->rotation_sigma_deg && moved <= last->position_sigma_m) pixels = last->pixels;
  }
  *reused_geometry = last.has_value();
  *reused_pixels = pixels != nullptr;
  // The progress of the two halves, as ForwardModel's own: form factors, then pixels.
  auto half = [&](double offset) -> Progress {
    if (!progress) return {};
    return [=](double f) { return progress(offset + 0.5 * f); };
  };
  auto forward = std::make_unique<const ForwardModel>(
      bundle.scene, tags, r.camera, r.cam_from_world,
      last ? last->geometry : BuildForwardGeometry(bundle.scene, tags, settings.forward, half(0)), pixels,
      half(0.5));
  if (!pixels) {
    // The new view becomes the one later photos are compared with.
    last = RecoverCache::Entry{key,
                               forward->geometry(),
                               r.camera,
                               r.cam_from_world,
                               r.rotation_sigma_deg,
                               r.position_sigma_m,
                               forward->shared_pixels()};
  }
  return forward;
}

}  // namespace

RecoverResult Recover(RecoverRequest settings, ProgressSink& shown, const CancelToken& cancel) {
  const auto started = ProcessStart();
  CancellableProgress sink(shown, cancel);
  auto progress = [&](const char* stage) { return sink.Stage(stage); };
  Stopwatch clock;
  settings.forward.radiosity.max_memory_gib = settings.max_memory_gib;
  CheckOptions("options", [&] {
    settings.forward.Check();
    settings.recovery.Check();
    settings.ladder.Check();
  });
  settings.out =
      CheckOutputFolder("--out", settings.out, {settings.bundle, settings.registration}, settings.force)
          .string();
  sink.Begin("load bundle");
  const Bundle bundle = LoadBundle(settings.bundle);
  // A sixteenth of the model's largest extent: 0.25 m in a 4 m room, 35 mm
  // in the Cornell box; both within 1% and 2% of Cycles with the true
  // materials (docs/forward.md).
  settings.forward.radiosity.mesh.element_size =
      settings.element_size > 0 ? settings.element_size : bundle.scene.Bounds().sizes().maxCoeff() / 16;
  for (const Warning& w : bundle.warnings) sink.Warn(w);
  clock.Lap("load_bundle", "load bundle");

  RegisterOptions register_options;
  if (!settings.registration.empty()) register_options.reuse = settings.registration;
  register_options.every_shot =
      false;  // recovery uses one view; `lumiere register` reports every shot's pose
  sink.Begin("register");
  const BundleRegistration reg = RegisterBundle(bundle, register_options);
  clock.Lap("register", "register (detect, pose, index map, mask)");
  for (const Warning& w :
       BackFaceWarnings(bundle.scene, reg.seen_from_behind, settings.bundle + "/" + bundle.scene_file))
    sink.Warn(w);

  PhotoStage photo = ReadPhoto(bundle, reg, settings.single_frame);
  if (photo.photo.non_finite > 0)
    sink.Warn({bundle.frames[photo.frame].file, "",
               std::to_string(photo.photo.non_finite) +
                   " pixels are not finite (NaN or infinite): left out of every measurement and fit"});
  if (photo.photo.negative > 0)
    sink.Warn({bundle.frames[photo.frame].file, "",
               std::to_string(photo.photo.negative) +
                   " pixels are negative beyond the noise: left out of every measurement and fit"});
  clock.Lap("radiance_image", "radiance image");

  // The budget's seconds left now, less the reserve for writing (kWriteSecondsPerPixel).
  const double write_reserve =
      kWriteSecondsPerPixel * double(reg.registration.camera.width) * reg.registration.camera.height;
  auto budget_left = [&] { return settings.budget - SecondsSince(started) - write_reserve; };
  BudgetStage budget;
  if (settings.budget > 0) {
    budget = PlanForBudget(bundle, reg, budget_left(), &settings, sink);
    clock.Lap("budget", "budget plan (pilot)");
  }
  bool reused_geometry = false, reused_pixels = false;
  auto forward = ForwardFor(bundle, reg.registration, settings, budget.plan.has_value(),
                            progress("radiosity"), &reused_geometry, &reused_pixels);
  sink.Done();
  const size_t elements = forward->system().size();
  clock.Lap("form_factors_and_pixel_geometry",
            "form factors and pixel geometry (" + std::to_string(elements) + " elements)");
  if (budget.plan) budget.json["forward_s"] = clock.stages().back().seconds;

  std::vector<uint8_t> usable;
  const size_t jpeg_dropped = UsablePixels(reg, photo, *forward, settings.recovery.min_pixels, &usable);
  // The tags' paper measures the forward model's bias (the ladder's thresholds).
  const bool scale_fixed = photo.photo.scale_known || photo.reference.emission.size();
  const PhotometricReference& bias_reference = scale_fixed ? photo.tag_paper : photo.reference;
  // The ladder plans its glossy samples and climbs for what the budget leaves (core/inverse/ladder.h).
  if (budget.plan) settings.ladder.seconds = std::max(1e-3, budget_left());
  Recovery result =
      RecoverMaterials(*forward, photo.photo.radiance, usable, settings.recovery, settings.ladder,
                       photo.photo.scale_known ? nullptr : &photo.reference, progress("recovery"),
                       bias_reference.pixels.empty() ? nullptr : &bias_reference);
  if (budget.plan) LadderBudget(result, settings.ladder.seconds, &budget, sink);
  const RecoveryChecks checks = CheckRecovery(
      bundle, reg, photo, *forward, result, bias_reference,
      scale_fixed || photo.reference.pixels.empty() ? nullptr : &photo.reference, settings.recovery);
  sink.Done();
  // Writing needs none of the forward model, the photo as read (recovery has
  // it in radiance) or the last pass's per-pixel irradiance: released here,
  // they would be most of what the outputs' pictures add to the peak
  // (docs/ladder.md, "Memory").
  const std::vector<int> pixel_object = forward->pixels().object;  // for the report's histograms
  forward.reset();
  photo.photo.radiance = Image();
  result.diffuse.final.pixel_irradiance = {};
  result.diffuse.final.image = Image();
  // What was freed lies mostly in the middle of the heap (glibc raises its
  // mmap threshold after the first large free, so later buffers come from
  // the heap): handed back to the system here, else the outputs' pictures
  // are added on top of the recovery's peak.
  malloc_trim(0);
  clock.Lap("recovery", "recovery (" + std::to_string(result.error_per_iteration.size()) +
                            " diffuse passes, " + std::to_string(result.rounds) +
                            (result.rounds == 1 ? " round)" : " rounds)"));

  sink.Begin("write outputs");
  const RecoverState state{settings, bundle, reg,          photo,         budget,
                           result,   checks, jpeg_dropped, clock.stages()};
  const ObjectsJson objects = MaterialsObjects(state);
  RecoverResult out;
  out.materials = MaterialsDocument(state, objects.objects);
  out.objects = objects.verdicts;
  WriteOutputs({settings, bundle, reg, photo, result, objects, out.materials, usable, pixel_object, elements},
               clock);
  sink.Done();  // the terminal's line cleared before the summary
  out.stages = clock.stages();
  out.out = settings.out;
  out.reused_geometry = reused_geometry;
  out.reused_pixels = reused_pixels;
  return out;
}

}  // namespace lumiere
