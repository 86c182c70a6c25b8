// `lumiere recover BUNDLE --out DIR`: registers the camera, simulates the
// room's global illumination and recovers each object's reflectance (the
// diffuse rung of the ladder), writing the spec's material output.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <set>
#include <sstream>

#include "app/commands.h"
#include "app/output.h"
#include "app/recover.h"
#include "app/report.h"
#include "calib/photometric.h"
#include "calib/register_bundle.h"
#include "core/bracket.h"
#include "core/budget.h"
#include "core/display.h"
#include "core/edge_alignment.h"
#include "core/forward.h"
#include "core/image_io.h"
#include "core/inverse.h"
#include "core/json_field.h"
#include "core/radiometric_check.h"
#include "core/raycaster.h"
#include "core/seconds.h"
#include "core/text_file.h"
#include "core/unobserved_light.h"
#include "core/usable_mask.h"

namespace lumiere {
namespace {

// `--budget`: the forward model's share of what is left after registration,
// and the writing's seconds per pixel (reserved first). Measured at the
// defaults on a quiet machine: recovery takes 1.4 (room_diffuse) to 5.1
// (room_ladder) times the forward model, and its cost falls with the same
// settings (elements, samples, passes), so the forward model gets 1 / (1 +
// 5) of the time, the costlier room's ratio (a simple room spends less than
// it was given; room_ladder still overruns by 30-60%: docs/forward.md, "Time
// budget"). Writing takes 1.3-2.5 us a pixel (640 x 480 and 1280 x 960).
constexpr double kForwardShare = 1.0 / 6;
constexpr double kWriteSecondsPerPixel = 2e-6;

// When this process started (the budget counts its start, loading some 280
// shared libraries, too): now less its age from /proc/self/stat (clock
// ticks since boot) and /proc/uptime; now where those cannot be read.
std::chrono::steady_clock::time_point ProcessStart() {
  const auto now = std::chrono::steady_clock::now();
  std::ifstream stat("/proc/self/stat"), uptime("/proc/uptime");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const size_t paren = text.rfind(')');  // the command name may hold spaces
  double up = 0;
  if (paren == std::string::npos || !(uptime >> up)) return now;
  std::istringstream fields(text.substr(paren + 2));
  std::string field;
  for (int i = 3; i <= 22 && fields >> field; ++i)  // field 22: starttime
    if (i == 22) {
      const double age = up - std::stod(field) / double(sysconf(_SC_CLK_TCK));
      if (age >= 0 && age < 3600)
        return now - std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(age));
    }
  return now;
}

// The run's stages: each one's time and the rays it traced.
class Stopwatch {
 public:
  void Lap(std::string key, std::string name) {
    const auto now = std::chrono::steady_clock::now();
    const uint64_t rays = RayCaster::RaysTraced();
    stages_.push_back(
        {std::move(key), std::move(name), std::chrono::duration<double>(now - last_).count(), rays - rays_});
    last_ = now;
    rays_ = rays;
  }
  const std::vector<ReportStage>& stages() const { return stages_; }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  uint64_t rays_ = RayCaster::RaysTraced();
  std::vector<ReportStage> stages_;
};

// materials.json's `rays`: the rays traced per stage (writing the outputs
// traces none), and their total.
nlohmann::json RaysJson(const std::vector<ReportStage>& stages) {
  nlohmann::json per_stage = nlohmann::json::object();
  uint64_t total = 0;
  for (const ReportStage& s : stages) per_stage[s.key] = s.rays, total += s.rays;
  return {{"total", total}, {"per_stage", per_stage}};
}

// The spec's relative L1 error over the pixels flagged in `usable`.
double RelativeError(const Image& photo, const Image& synthetic, const std::vector<uint8_t>& usable) {
  double difference = 0, sum = 0;
  for (size_t i = 0; i < usable.size(); ++i)
    if (usable[i])
      for (int c = 0; c < 3; ++c) {
        difference += std::abs(photo.pixels[3 * i + c] - synthetic.pixels[3 * i + c]);
        sum += photo.pixels[3 * i + c];
      }
  return sum > 0 ? difference / sum : 0.0;
}

// The frame whose radiance is measured: the most faithful of the detection
// frame's shot (a float frame if there is one), never two of one shot.
size_t RadianceFrame(const Bundle& bundle, size_t detection_frame) {
  const int shot = bundle.frames[detection_frame].shot;
  for (size_t i = 0; i < bundle.frames.size(); ++i)
    if (bundle.frames[i].shot == shot && bundle.frames[i].header.is_float) return i;
  return detection_frame;
}

// The radiance image from an exposure bracket: when the bundle's frames form
// one (two shots or more, 8-bit frames with exposure_time_s, one response,
// no black level or flat field), the shots merged through the frames' own
// response (Debevec's hat weights, black and saturated codes masked;
// docs/radiometry.md). Nullopt otherwise: recovery then reads one frame.
std::optional<RadianceImage> MergedRadiance(const Bundle& bundle, nlohmann::json* description) {
  std::set<int> shots;
  for (const Frame& f : bundle.frames) {
    shots.insert(f.shot);
    if (!f.header.is_float && (!f.exposure_time_s || f.black_level || f.flat_field)) return std::nullopt;
  }
  if (shots.size() < 2) return std::nullopt;
  BundleBracket b;
  try {
    b = LoadBracket(bundle);
  } catch (const InputError&) {
    return std::nullopt;  // not a bracket lumiere can merge: one frame is used, as before
  }
  const Response& response = *bundle.frames[b.frames[0]].response;
  for (size_t i : b.frames)
    if (bundle.frames[i].response->Name() != response.Name()) return std::nullopt;
  RecoveredResponse table;  // the frames' response as a table, with the default masks
  const int top = (1 << table.bits) - 1;
  for (int z = 0; z <= top; ++z)
    if (response.Saturated(double(z) / top)) {
      table.saturation_code = std::min(table.saturation_code, z);
      break;
    }
  for (int c = 0; c < 3; ++c)
    for (int z = 0; z <= top; ++z)
      table.log_linear[c].push_back(std::log(std::max(response.ToLinear(double(z) / top, c), 1e-9)));
  const MergedBracket merged = MergeBracket(b.bracket, table);
  RadianceImage out;
  out.radiance = merged.radiance;
  out.saturated = merged.saturated;
  out.scale_known = b.scale_per_exposure.has_value();
  if (out.scale_known)
    for (float& v : out.radiance.pixels) v = float(v / *b.scale_per_exposure);
  nlohmann::json files = nlohmann::json::array();
  for (size_t i : b.frames) files.push_back(bundle.frames[i].file);
  *description = {{"shots", b.frames.size()},
                  {"frames", files},
                  {"response", response.Name()},
                  {"saturated_in_every_shot", merged.saturated_pixels}};
  return out;
}

// Where the exposure scale came from, and how well the tags agree.
nlohmann::json PhotometricJson(bool known, const Frame& frame, const DiffuseRecovery& recovery,
                               const PhotometricReference& reference) {
  if (known) return {{"source", "frames.json exposure_scale"}, {"exposure_scale", *frame.exposure_scale}};
  nlohmann::json tags = nlohmann::json::array();
  double mean = 0, spread = 0;
  for (const auto& [id, s] : recovery.scale_per_tag) mean += s / recovery.scale_per_tag.size();
  for (const auto& [id, s] : recovery.scale_per_tag) {
    tags.push_back({{"id", id}, {"exposure_scale", s}});
    spread = std::max(spread, std::abs(s / mean - 1));
  }
  nlohmann::json out = {{"source", reference.source},
                        {"exposure_scale", recovery.scale},
                        {"reference_pixels", reference.pixels.size()}};
  if (!tags.empty()) out["per_tag"] = tags, out["largest_tag_deviation"] = spread;
  return out;
}

nlohmann::json Vec(const Eigen::Vector3d& v) {
  auto round = [](double x) { return std::round(x * 1e6) / 1e6; };
  return {round(v.x()), round(v.y()), round(v.z())};
}

}  // namespace

CommandRun AddRecoverCommand(CLI::App& app, const std::function<bool()>& interrupted) {
  auto options = std::make_shared<RecoverSettings>();
  CLI::App* command = app.add_subcommand(
      "recover",
      "Register, simulate the global illumination and recover each surface's reflectance by the simplest "
      "model that "
      "explains the photo (diffuse, mirror, diffuse + mirror, isotropic or anisotropic Ward)");
  command->add_option("BUNDLE", options->bundle, "The bundle folder")->required();
  command->add_option("--out", options->out, "Output folder (replaced as a whole when done)")->required();
  CLI::Option* element_size =
      command
          ->add_option("--element-size", options->element_size,
                       "Radiosity element size, metres (default: the model's largest extent / 16)")
          ->check(CLI::Range(0.005, 10.0));
  command
      ->add_option(
          "--budget", options->budget,
          "Seconds for the whole command, from its start: the finest setting (elements, rays, passes) "
          "predicted to fit, from a pilot on this scene and machine; a plan, not a deadline "
          "(docs/forward.md, \"Time budget\")")
      ->check(CLI::Range(0.1, 3600.0))
      ->excludes(element_size);
  command->add_option("--iterations", options->recovery.max_iterations, "Most inverse iterations")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  command
      ->add_option_function<std::string>(
          "--diffuse-solver",
          [options](const std::string& name) {
            options->recovery.solver = name == "joint" ? DiffuseSolver::kJoint : DiffuseSolver::kIterate;
          },
          "How the diffuse passes correct the reflectances: joint (Newton on all at once, the default) or "
          "iterate (each object to its own least squares in turn; docs/forward.md)")
      ->check(CLI::IsMember({"iterate", "joint"}));
  command
      ->add_option("--threshold-factor", options->ladder.threshold_factor,
                   "The ladder's thresholds: this factor times the larger of the image noise and the forward "
                   "model's error on the tags' paper (docs/forward.md)")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
  command->add_flag(
      "--single-frame", options->single_frame,
      "Read one frame even when the shots form an exposure bracket (default: merge the bracket)");
  command->add_option(
      "--registration", options->registration,
      "Reuse an earlier registration.json (from `lumiere register`) instead of detecting the tags");
  command->add_flag("--quiet", options->quiet, "No progress or summary on the terminal");
  command->add_flag("--json", options->json, "Print materials.json on stdout");
  return [options, interrupted] { return RunRecover(*options, interrupted); };
}

int RunRecover(RecoverSettings settings, const std::function<bool()>& interrupted) {
  const auto started = ProcessStart();
  ProgressLine line(settings.quiet, interrupted);
  auto progress = [&](const char* stage) { return line.Stage(stage); };
  auto done = [&] { line.Done(); };
  Stopwatch clock;
  const Bundle bundle = LoadBundle(settings.bundle);
  // A sixteenth of the model's largest extent: 0.25 m in a 4 m room, 35 mm
  // in the Cornell box; both within 1% and 2% of Cycles with the true
  // materials (docs/forward.md).
  settings.forward.radiosity.mesh.element_size =
      settings.element_size > 0 ? settings.element_size : bundle.scene.Bounds().sizes().maxCoeff() / 16;
  if (!settings.quiet)
    for (const Warning& w : bundle.warnings) std::cerr << "warning: " << w.ToString() << "\n";
  clock.Lap("load_bundle", "load bundle");

  RegisterOptions register_options;
  if (!settings.registration.empty()) register_options.reuse = settings.registration;
  register_options.every_shot =
      false;  // recovery uses one view; `lumiere register` reports every shot's pose
  const BundleRegistration reg = RegisterBundle(bundle, register_options);
  clock.Lap("register", "register (detect, pose, index map, mask)");

  const size_t frame = RadianceFrame(bundle, reg.frame);
  nlohmann::json bracket_used;
  std::optional<RadianceImage> merged;
  if (!settings.single_frame) merged = MergedRadiance(bundle, &bracket_used);
  Image frame_values;  // the frame's codes, for the noise check (core/radiometric_check.h)
  ImageHeader frame_header;
  RadianceImage photo =
      merged ? std::move(*merged) : LoadRadiance(bundle, bundle.frames[frame], &frame_values, &frame_header);
  const PhotometricReference tag_paper = TagPaperReference(bundle, reg, photo.saturated);
  // What noise through the response curve does to each object's mean (a
  // merged bracket has no one frame of codes: not measured there).
  NoiseBias noise;
  auto codes = [&](double sigma) {  // normalised code units to codes (0 for float frames)
    return noise.measured && noise.bits > 0 && noise.bits < 31 ? sigma * double((1u << noise.bits) - 1) : 0.0;
  };
  if (!merged) {
    noise = MeasureNoiseBias(frame_values, frame_header, *bundle.frames[frame].response,
                             bundle.frames[frame].black_level.value_or(0.0), reg.index_map, reg.mask.usable,
                             photo.saturated, bundle.scene.objects.size(), tag_paper);
    frame_values = Image();
  }
  // Where the photo's edges are against the model's (core/edge_alignment.h).
  const EdgeAlignment edges = MeasureEdgeAlignment(photo.radiance, reg.index_map);
  const bool edges_off = edges.measured && edges.Offset() > reg.mask_radius;
  // Without exposure_scale, the tags' paper of known albedo fixes it.
  PhotometricReference reference;
  if (!photo.scale_known) {
    reference = tag_paper;
    std::string no_emitter;
    if (reference.pixels.empty()) reference = EmitterReference(bundle, reg, photo.saturated, &no_emitter);
    if (reference.pixels.empty())
      throw std::runtime_error("frames.json gives no exposure_scale for " + bundle.frames[frame].file +
                               ", and neither the tags' paper nor an emitter can give it (" + no_emitter +
                               "): lumiere needs exposure_scale, tags with paper_albedo in tags.json seen "
                               "unsaturated, or an unsaturated "
                               "visible emitter of known Ke");
  }
  clock.Lap("radiance_image", "radiance image");

  const TagSet* tags = bundle.tags ? &*bundle.tags : nullptr;
  nlohmann::json budget_json = nullptr;
  std::optional<BudgetPlan> plan;
  // The budget's seconds left now, less the reserve for writing (kWriteSecondsPerPixel).
  const double write_reserve =
      kWriteSecondsPerPixel * double(reg.registration.camera.width) * reg.registration.camera.height;
  auto budget_left = [&] { return settings.budget - SecondsSince(started) - write_reserve; };
  if (settings.budget > 0) {
    // What is left after registration goes a sixth to the forward model, the
    // rest to recovery (core/budget.h, docs/forward.md). A plan, not a
    // deadline: nothing is cut short.
    const double left = budget_left();
    plan = PlanBudget(bundle.scene, tags, reg.registration.camera, reg.registration.cam_from_world,
                      settings.forward.radiosity, settings.forward.radiosity.mesh.element_size,
                      kForwardShare * std::max(left, 0.0));
    settings.forward.radiosity.mesh.element_size = plan->element_size;
    settings.forward.synthetic.emitter_samples = plan->setting.emitter_samples;
    settings.ladder.specular.emitter_samples = plan->setting.glossy_samples;
    settings.recovery.max_iterations =
        std::min(settings.recovery.max_iterations, plan->setting.max_iterations);
    settings.ladder.max_climb_pixels = plan->setting.climb_pixels;
    budget_json = {{"seconds", settings.budget},
                   {"element_size_m", plan->element_size},
                   {"elements", plan->elements},
                   {"emitter_samples", plan->setting.emitter_samples},
                   {"glossy_samples", plan->setting.glossy_samples},
                   {"max_iterations", settings.recovery.max_iterations},
                   {"climb_pixels", plan->setting.climb_pixels},
                   {"predicted_forward_s", plan->predicted_forward_s},
                   {"forward_share_s", kForwardShare * std::max(left, 0.0)},
                   {"fits", plan->fits},
                   {"pilot_s", plan->pilot_s}};
    if (!settings.quiet) {
      std::cerr << "budget " << settings.budget << " s: elements " << plan->element_size << " m ("
                << plan->elements << "), " << plan->setting.emitter_samples * plan->setting.emitter_samples
                << " shadow rays, " << plan->setting.glossy_samples * plan->setting.glossy_samples
                << " glossy samples; forward model "
                << "predicted " << plan->predicted_forward_s << " s\n";
      if (!plan->fits)
        std::cerr << "warning: even the coarsest setting is predicted over the budget's share for the "
                     "forward model\n";
    }
    clock.Lap("budget", "budget plan (pilot)");
  }
  auto forward = std::make_unique<const ForwardModel>(bundle.scene, tags, reg.registration.camera,
                                                      reg.registration.cam_from_world, settings.forward,
                                                      progress("radiosity"));
  done();
  const size_t elements = forward->system().size();
  clock.Lap("form_factors_and_pixel_geometry",
            "form factors and pixel geometry (" + std::to_string(elements) + " elements)");
  if (plan) budget_json["forward_s"] = clock.stages().back().seconds;

  std::vector<uint8_t> usable(reg.mask.usable.size(), 0);
  for (size_t i = 0; i < usable.size(); ++i)
    usable[i] = reg.mask.usable[i] && !photo.saturated[i] && reg.index_map.ids[i] >= 1 &&
                int(reg.index_map.ids[i]) - 1 == forward->pixels().object[i];
  // A JPEG's blocks that an edge crosses hold the coding's error: not measurements (core/usable_mask.h).
  size_t jpeg_dropped = 0;
  if (!merged && frame_header.format == "jpeg")
    jpeg_dropped = DropCompressionBlocks(reg.index_map, kJpegBlock, settings.recovery.min_pixels, &usable);
  // The tags' paper measures the forward model's bias (the ladder's thresholds).
  PhotometricReference paper;
  if (photo.scale_known || reference.emission.size()) paper = tag_paper;
  const PhotometricReference& bias_reference =
      photo.scale_known || reference.emission.size() ? paper : reference;
  // The ladder plans its glossy samples and climbs for what the budget leaves (core/ladder.h).
  if (plan) settings.ladder.seconds = std::max(1e-3, budget_left());
  Recovery result = RecoverMaterials(*forward, photo.radiance, usable, settings.recovery, settings.ladder,
                                     photo.scale_known ? nullptr : &reference, progress("recovery"),
                                     bias_reference.pixels.empty() ? nullptr : &bias_reference);
  const DiffuseRecovery& recovery = result.diffuse;
  if (plan && result.plan.glossy_samples > 0)
    budget_json["ladder"] = {{"seconds", settings.ladder.seconds},
                             {"available_s", result.plan.available_s},
                             {"glossy_samples", result.plan.glossy_samples},
                             {"predicted_s", result.plan.predicted_s},
                             {"fits", result.plan.fits},
                             {"pilot_s", result.plan.pilot_s},
                             {"skipped", result.plan.skipped}};
  if (plan && !settings.quiet && result.plan.glossy_samples > 0) {
    std::cerr << "budget: the ladder at " << result.plan.glossy_samples * result.plan.glossy_samples
              << " glossy samples, predicted " << result.plan.predicted_s << " s of "
              << result.plan.available_s << " s left\n";
    for (const std::string& s : result.plan.skipped) std::cerr << "budget: skipped " << s << "\n";
  }
  // The tags' paper as a test of the radiometric chain (core/inverse.h, docs/stability.md).
  const PaperCheck paper_check = CheckPaper(recovery, bias_reference, settings.recovery.min_pixels);
  const bool paper_wrong = paper_check.Error() > settings.recovery.max_paper_error;
  const std::string paper_why =
      "the tags' paper of known albedo comes out wrong in this photo: its black cells at " +
      std::to_string(paper_check.ratio).substr(0, 5) + " x the white cells' scale, an rd error of " +
      std::to_string(paper_check.Error()).substr(0, 5) + " on them, over " +
      std::to_string(settings.recovery.max_paper_error).substr(0, 5) +
      " (a wrong response curve, a pose off by a pixel or more, or a spoiled image)";
  // The chain's error the paper shows beyond what the noise explains
  // (core/radiometric_check.h). Not on a merged bracket: its paper ratio is
  // the merge's own (room_bracket: 1.39 with every rd within the goal;
  // docs/stability.md), not a measure of one frame's curve.
  const CurveCheck chain = merged ? CurveCheck{} : CheckCurve(paper_check, noise);
  // Where no paper is seen at all, nothing in the photo checks the light of
  // the unobserved objects, whose rd is a guess (the observed mean): how far
  // that guess moves each observed rd (core/unobserved_light.h). With the
  // paper in view it sets the scale or fits them, and this is not measured.
  std::vector<size_t> guessed;
  if (bias_reference.pixels.empty())
    for (size_t o = 0; o < recovery.objects.size(); ++o)
      if (recovery.objects[o].model == "unobserved") guessed.push_back(o);
  const UnobservedSensitivity unobserved = MeasureUnobservedSensitivity(*forward, recovery, guessed);
  // A saturated pixel bounds the radiance from below. Where an object left on
  // the diffuse rung is predicted under the clipped value by more than its
  // threshold, the photo shows light that rung cannot explain, on pixels
  // that cannot be fitted: a clipped highlight (docs/forward.md, "Highlights
  // clipped in every frame"). Compared in the pixel's brightest channel (the
  // clipped one; the others are measurements, not bounds), on the mask's
  // pixels off the contours.
  std::vector<size_t> clipped_above(bundle.scene.objects.size(), 0);
  for (size_t i = 0; i < usable.size(); ++i) {
    if (!photo.saturated[i] || !reg.mask.usable[i] || reg.index_map.ids[i] < 1) continue;
    const size_t o = reg.index_map.ids[i] - 1;
    if (int(o) != forward->pixels().object[i] || recovery.objects[o].model != "diffuse" ||
        result.ladder[o].chosen != 0)
      continue;
    const float* L = &recovery.radiance.pixels[3 * i];
    const int c = int(std::max_element(L, L + 3) - L);
    if (result.image.pixels[3 * i + c] < (1 - result.ladder[o].threshold) * L[c]) ++clipped_above[o];
  }
  done();
  // Writing needs none of the forward model, the photo as read (recovery has
  // it in radiance) or the last pass's per-pixel irradiance: released here,
  // they would be most of what the outputs' pictures add to the peak
  // (docs/forward.md, the ladder's "Memory").
  std::vector<int> pixel_object = forward->pixels().object;  // for the report's histograms
  forward.reset();
  photo.radiance = Image();
  result.diffuse.final.pixel_irradiance = {};
  result.diffuse.final.image = Image();
  clock.Lap("recovery", "recovery (" + std::to_string(result.error_per_iteration.size()) +
                            " diffuse passes, " + std::to_string(result.rounds) +
                            (result.rounds == 1 ? " round)" : " rounds)"));

  // materials.json (shared/spec/bundle.md).
  auto round = [](double x) { return std::round(x * 1e6) / 1e6; };
  auto rounded = [&](const std::vector<double>& v) {
    nlohmann::json out = nlohmann::json::array();
    for (double x : v) out.push_back(round(x));
    return out;
  };
  nlohmann::json objects = nlohmann::json::object();
  std::vector<std::pair<std::string, std::shared_ptr<const TextureMap>>> textured;  // maps/ to write
  std::vector<std::pair<std::string, std::vector<double>>> histories;               // per fitted object
  for (size_t o = 0; o < bundle.scene.objects.size(); ++o) {
    const ObjectFit& f = recovery.objects[o];
    const LadderObject& lo = result.ladder[o];
    nlohmann::json j = {{"model", f.model}, {"pixels", f.pixels}, {"reliable", f.reliable}};
    if (f.pixels_through_mirror > 0) j["pixels_through_mirror"] = f.pixels_through_mirror;
    std::string why = f.why;
    if (f.model == "emitter") {
      j["Ke"] = Vec(f.Ke);
    } else if (lo.chosen >= 0) {
      const Rung& r = lo.rungs[lo.chosen];
      j["model"] = r.model;
      j["rd"] = Vec(r.model == "diffuse" ? f.rd : r.rd);
      if (r.model == "diffuse") j["rd_stderr"] = Vec(f.rd_stderr);
      if (r.model != "diffuse") j["rs"] = Vec(r.rs);
      if (r.model == "isotropic") {
        j["alpha"] = round(r.alpha);
        j["rs_stderr"] = Vec(lo.rs_stderr);
        j["alpha_stderr"] = round(lo.alpha_stderr);
      }
      if (r.model == "anisotropic") {
        j["alpha_x"] = round(r.alpha);
        j["alpha_y"] = round(r.alpha_y);
        j["direction"] = Vec(r.direction);
        j["rs_stderr"] = Vec(lo.rs_stderr);
        j["alpha_x_stderr"] = round(lo.alpha_stderr);
        j["alpha_y_stderr"] = round(lo.alpha_y_stderr);
        j["direction_stderr_deg"] = round(lo.direction_stderr_deg);
      }
      if (!lo.angle_curve.empty()) {
        nlohmann::json curve = nlohmann::json::array();
        for (const auto& [angle, error] : lo.angle_curve) curve.push_back({angle, round(error)});
        j["angle_curve"] = curve;  // the anisotropy direction search: [degrees, error]
      }
      if (r.model == "textured") {
        const std::string name = bundle.scene.objects[o].name;
        j["map"] = "maps/" + name + "_rd.exr";
        j["map_png"] = "maps/" + name + "_rd.png";
        j["texels"] = {r.texture->width, r.texture->height};
        j["texels_unseen"] = r.texture->width * r.texture->height - r.texture->seen;
        textured.emplace_back(name, r.texture);
      }
      if (!r.variant.empty()) j["variant"] = r.variant;
      j["error"] = round(r.model == "diffuse" && lo.rungs.size() == 1 ? f.error : r.error);
      j["threshold"] = round(lo.threshold);
      j["noise"] = round(lo.noise);
      nlohmann::json rungs = nlohmann::json::array();
      for (const Rung& t : lo.rungs) {
        nlohmann::json rj = {
            {"model", t.model},
            {"error", round(t.model == "diffuse" && lo.rungs.size() == 1 ? f.error : t.error)}};
        if (!t.variant.empty()) rj["variant"] = t.variant;
        if (lo.rungs.size() > 1) rj["bic"] = round(t.bic);
        if (t.threshold > 0) rj["threshold"] = round(t.threshold);  // a glossy rung's own (docs/forward.md)
        rungs.push_back(rj);
      }
      j["rungs"] = rungs;
      j["highlight_visible"] = lo.highlight_visible;
      if (!lo.untested.empty()) j["higher_rungs"] = lo.untested;
      if (!lo.overturned.empty()) j["ladder_note"] = lo.overturned;
      if (!lo.confirmed) {
        j["reliable"] = false;
        why = (why.empty() ? "" : why + "; ") +
              (!lo.cut.empty() ? lo.cut + " (kept: " + r.model + ")"
                               : std::string("no rung tried explains its pixels within its threshold ") +
                                     std::to_string(lo.threshold).substr(0, 5) + " (kept: " + r.model +
                                     ", error " + std::to_string(r.error).substr(0, 5) + ")");
      }
    } else {
      j["rd"] = Vec(f.rd);
      if (f.model == "diffuse") {  // observed only through mirrors: not on the ladder
        j["rd_stderr"] = Vec(f.rd_stderr);
        j["error"] = round(f.error);
      }
    }
    // The object's error in every diffuse pass of every round (-1, null in
    // materials.json: not fitted in that pass), for materials.json and the report.
    std::vector<double> history;
    for (const std::vector<double>& pass : result.object_error_per_iteration)
      history.push_back(o < pass.size() ? pass[o] : -1.0);
    if (std::any_of(history.begin(), history.end(), [](double e) { return e >= 0; })) {
      nlohmann::json h = nlohmann::json::array();
      for (double e : history) h.push_back(e >= 0 ? nlohmann::json(round(e)) : nlohmann::json(nullptr));
      j["error_per_iteration"] = h;
      histories.emplace_back(bundle.scene.objects[o].name, std::move(history));
    }
    if (paper_wrong && f.model != "unobserved" && f.model != "emitter") {
      j["reliable"] = false;
      why = (why.empty() ? "" : why + "; ") + paper_why;
    }
    if (edges_off && f.model != "unobserved") {
      std::ostringstream text;
      text << std::setprecision(2) << "the photo's edges lie " << (edges.at_window ? "at least " : "")
           << edges.Offset() << " px from the model's (" << edges.dx << ", " << edges.dy
           << "), more than the usable pixels' " << reg.mask_radius
           << " px margin from the contours: the pose or the model is off, and its pixels "
           << "mix with its neighbours'";
      j["reliable"] = false;
      why = (why.empty() ? "" : why + "; ") + text.str();
    }
    if (clipped_above[o] > 0) j["clipped_above_diffuse_pixels"] = clipped_above[o];
    if (clipped_above[o] >= settings.recovery.min_pixels) {
      j["reliable"] = false;
      why = (why.empty() ? "" : why + "; ") + "the photo is saturated on " +
            std::to_string(clipped_above[o]) +
            " of its pixels where the diffuse rung predicts less than the clipped value by more than its "
            "threshold: light it cannot explain (a clipped highlight), on pixels that cannot be fitted";
    }
    if (unobserved.measured && f.model == "diffuse") {
      j["unobserved_rd_error"] = round(unobserved.rd_error[o]);
      if (unobserved.rd_error[o] > settings.recovery.max_paper_error) {
        std::ostringstream text;
        text << std::setprecision(2)
             << "no tags' paper is seen to check the light of the unobserved objects, whose "
             << "rd is a guess (the observed objects' mean): moved by their spread ("
             << unobserved.spread.mean() << "), this rd moves by " << unobserved.rd_error[o] << ", over "
             << settings.recovery.max_paper_error;
        j["reliable"] = false;
        why = (why.empty() ? "" : why + "; ") + text.str();
      }
    }
    if (f.model != "unobserved" && f.model != "emitter" && o < noise.objects.size() &&
        noise.objects[o].pixels > 0) {
      // What the photo's noise and response curve do to this rd, predicted
      // from the photo (core/radiometric_check.h); over the goal, it is not
      // a measurement of the surface.
      const Eigen::Vector3d rd =
          lo.chosen >= 0 && lo.rungs[lo.chosen].model != "diffuse" ? lo.rungs[lo.chosen].rd : f.rd;
      const CodeStatistics& stats = noise.objects[o];
      const double noise_error = NoiseRdError(stats, rd);
      const double curve_error = CurveRdError(chain, rd);
      j["radiometric_check"] = {{"noise_codes", round(codes(stats.sigma))},
                                {"noise_bias", Vec(stats.noise_bias)},
                                {"noise_rd_error", round(noise_error)},
                                {"curve_rd_error", round(curve_error)}};
      const double goal = settings.recovery.max_paper_error;
      auto text = [](double x, int precision) {
        std::ostringstream out;
        out << std::setprecision(precision) << x;
        return out.str();
      };
      if (noise.measured && noise_error > goal) {
        j["reliable"] = false;
        why = (why.empty() ? "" : why + "; ") + "the photo's noise (" + text(codes(stats.sigma), 3) +
              " codes) through its response curve, clipped and with saturated codes dropped, moves this "
              "object's mean by " +
              text(100 * stats.noise_bias.mean(), 2) + "%: an rd error of about " + text(noise_error, 2) +
              ", over " + text(goal, 2);
      }
      if (curve_error > goal) {
        j["reliable"] = false;
        why = (why.empty() ? "" : why + "; ") +
              "the tags' paper shows the photo's values off linear in radiance " + "(its black cells at " +
              text(paper_check.ratio, 4) + " x the white cells' scale, where the noise " + "explains " +
              text(chain.noise_ratio, 4) + ": a wrong response curve, or a spoiled image); " +
              text(100 * chain.relative_error, 2) + "% of this object's rd is " + text(curve_error, 2) +
              ", over " + text(goal, 2);
      }
    }
    if (!reg.registration.reliable && f.model != "unobserved") {
      // Every measurement goes through the pose: a poor one spoils them all.
      j["reliable"] = false;
      j["why"] = (why.empty() ? "" : why + "; ") + std::string("the registration is unreliable (") +
                 (reg.registration.notes.empty() ? "see registration.json" : reg.registration.notes.back()) +
                 ")";
    } else if (!why.empty()) {
      j["why"] = why;
    }
    objects[bundle.scene.objects[o].name] = j;
  }
  nlohmann::json materials = {
      {"lumiere",
       {{"version", "0.1.0"},
        {"bundle", settings.bundle},
        {"frame", bundle.frames[frame].file},
        {"options",
         {{"element_size_m", settings.forward.radiosity.mesh.element_size},
          {"max_iterations", settings.recovery.max_iterations},
          {"min_pixels", settings.recovery.min_pixels}}},
        {"iterations", recovery.iterations},
        {"photometric_scale", PhotometricJson(photo.scale_known, bundle.frames[frame], recovery, reference)},
        {"radiometry",
         {{"response", bundle.frames[frame].response->Name()},
          {"black_level", bundle.frames[frame].black_level.value_or(0.0)},
          {"flat_field", bundle.frames[frame].flat_field ? nlohmann::json(*bundle.frames[frame].flat_field)
                                                         : nlohmann::json(nullptr)},
          {"bracket", bracket_used},
          {"jpeg_block_pixels_dropped", jpeg_dropped}}},
        {"paper_check",
         {{"measured", paper_check.measured},
          {"white_pixels", paper_check.white_pixels},
          {"black_pixels", paper_check.black_pixels},
          {"white_radiance", round(paper_check.white_radiance)},
          {"black_radiance", round(paper_check.black_radiance)},
          {"ratio", round(paper_check.ratio)},
          {"ratio_stderr", round(paper_check.ratio_stderr)},
          {"rd_error", round(paper_check.Error())},
          {"max_rd_error", settings.recovery.max_paper_error},
          {"passed", !paper_wrong}}},
        {"edge_alignment",
         {{"measured", edges.measured},
          {"dx_px", round(edges.dx)},
          {"dy_px", round(edges.dy)},
          {"at_window", edges.at_window},
          {"contour_pairs", edges.contour_pairs},
          {"contrast_gain", round(edges.contrast_gain)},
          {"max_offset_px", reg.mask_radius},
          {"passed", !edges_off}}},
        {"radiometric_check",
         {{"noise_measured", noise.measured},
          {"noise_codes", round(codes(noise.sigma))},
          {"curve_measured", chain.measured},
          {"noise_ratio", round(chain.noise_ratio)},
          {"relative_error", round(chain.relative_error)},
          {"max_rd_error", settings.recovery.max_paper_error}}},
        {"ladder",
         {{"rungs",
           {"diffuse", "specular (perfect, imperfect)", "diffuse_specular", "isotropic", "anisotropic",
            "textured"}},
          {"bias", round(result.bias)},
          {"bias_source", result.bias_source},
          {"threshold_factor", settings.ladder.threshold_factor},
          {"rounds", result.rounds}}},
        {"convergence",
         {{"error_per_iteration", rounded(result.error_per_iteration)}, {"round_start", result.round_start}}},
        {"rays", RaysJson(clock.stages())},
        {"budget", budget_json}}},
      {"objects", objects}};

  StagedDir out(settings.out);
  const auto& dir = out.path();
  WriteFileAtomic(dir / "materials.json", ToJsonText(materials, 1) + "\n");
  WriteImage(dir / "synthetic.exr", result.image);
  // maps/ (the spec's orientation: first row the top): linear EXR, NaN where
  // no pixel fell; sRGB PNG, transparent there.
  if (!textured.empty()) std::filesystem::create_directories(dir / "maps");
  for (const auto& [name, map] : textured) {
    Image linear(map->width, map->height, 3), png(map->width, map->height, 4);
    for (size_t t = 0; t < map->rd.size(); ++t) {
      const bool seen = map->rd[t].allFinite();
      for (int c = 0; c < 3; ++c) {
        linear.pixels[3 * t + c] = float(map->rd[t][c]);
        png.pixels[4 * t + c] = seen ? float(SrgbEncode(map->rd[t][c])) : 0.0f;
      }
      png.pixels[4 * t + 3] = seen ? 1.0f : 0.0f;
    }
    WriteImage(dir / "maps" / (name + "_rd.exr"), linear, true);
    WriteImage(dir / "maps" / (name + "_rd.png"), png);
  }
  Image difference = recovery.radiance;
  for (size_t i = 0; i < difference.pixels.size(); ++i) difference.pixels[i] -= result.image.pixels[i];
  WriteImage(dir / "difference.exr", difference);
  for (size_t i = 0; i < usable.size(); ++i)  // the report's picture shows the usable pixels only
    if (!usable[i])
      difference.pixels[3 * i] = difference.pixels[3 * i + 1] = difference.pixels[3 * i + 2] = 0;
  WriteRegistration(bundle, reg, dir);
  // The report's pictures, the photo and the synthetic image at one display scale.
  const float scale = DisplayScale(recovery.radiance);
  WriteImage(dir / "photo.png", ToDisplay(recovery.radiance, scale));
  WriteImage(dir / "synthetic.png", ToDisplay(result.image, scale));
  const float range = 0.1f / scale;  // +/- 10% of the display's white
  WriteImage(dir / "difference.png", Diverging(difference, range));
  WriteImage(dir / "index_colour.png",
             IndexPicture(reg.index_map.ids, reg.index_map.width, reg.index_map.height));
  ReportInput report;
  report.bundle = settings.bundle;
  report.materials = materials;
  report.registration = RegistrationJson(bundle, reg);
  report.pictures = {
      {"Photo", bundle.frames[frame].file + ", in radiance, display-scaled", dir / "photo.png"},
      {"Synthetic", "lumiere's re-rendering with the recovered materials, same scale", dir / "synthetic.png"},
      {"Difference", "photo minus synthetic on the usable pixels (colour bar below)", dir / "difference.png"},
      {"Registration", "model edges (cyan), projected (green) and detected (red) tag corners",
       dir / "overlay.png"},
      {"Index map", "the surface each pixel sees, from the registered camera (tags brighter)",
       dir / "index_colour.png"},
      {"Usable pixels", "white: used for fitting (contours thickened, saturated pixels dropped)",
       dir / "mask.png"}};
  for (const auto& [name, map] : textured)
    report.pictures.push_back({name + " rd map",
                               std::to_string(map->width) + " x " + std::to_string(map->height) +
                                   " texels (maps/" + name + "_rd.png; transparent: not seen)",
                               dir / "maps" / (name + "_rd.png"), true});
  for (size_t o = 0; o < bundle.scene.objects.size(); ++o) {
    std::vector<size_t> members;
    for (size_t i = 0; i < usable.size(); ++i)
      if (usable[i] && pixel_object[i] == int(o)) members.push_back(i);
    if (members.size() >= settings.recovery.min_pixels)
      report.histograms.push_back(
          MakeHistogram(bundle.scene.objects[o].name, recovery.radiance, result.image, members));
  }
  report.error_per_iteration = result.error_per_iteration;
  report.round_start = result.round_start;
  report.object_error_per_iteration = std::move(histories);
  report.elements = elements;
  report.final_error = RelativeError(recovery.radiance, result.image, usable);
  report.difference_range = range;
  clock.Lap("write_outputs", "write outputs");
  report.stages = clock.stages();
  WriteReport(dir / "report.html", report);
  out.Commit();

  if (settings.json) {
    std::cout << ToJsonText(materials, 2) << "\n";
  } else if (!settings.quiet) {
    std::cout << std::fixed << std::setprecision(3);
    for (const auto& [name, m] : objects.items()) {
      std::cout << "  " << std::left << std::setw(16) << name << std::right << std::setw(11)
                << m["model"].get<std::string>();
      if (m.contains("rd"))
        std::cout << "  rd " << m["rd"][0].get<double>() << " " << m["rd"][1].get<double>() << " "
                  << m["rd"][2].get<double>();
      if (m.contains("error")) std::cout << "  error " << m["error"].get<double>();
      if (m.contains("Ke"))
        std::cout << "  Ke " << m["Ke"][0].get<double>() << " " << m["Ke"][1].get<double>() << " "
                  << m["Ke"][2].get<double>();
      if (m.contains("why")) std::cout << "  (" << m["why"].get<std::string>() << ")";
      std::cout << "\n";
    }
    double total = 0;
    for (const ReportStage& s : clock.stages()) {
      std::cout << "  " << std::setprecision(2) << std::setw(6) << s.seconds << " s " << std::setw(12)
                << s.rays << " rays  " << s.name << "\n";
      total += s.seconds;
    }
    std::cout << "recovered in " << total << " s; wrote " << settings.out
              << "/ (materials.json, synthetic.exr, "
              << "difference.exr, index.png, registration.json, report.html)\n";
  }
  return 0;
}

}  // namespace lumiere
