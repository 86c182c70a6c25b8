// materials.json (the spec's material output) from the recovery pipeline's
// typed results: per object its rung and parameters, the rungs tried, and
// every check that makes it unreliable, with the reason.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "core/base/format.h"
#include "core/base/output_folder.h"
#include "core/base/version.h"
#include "core/inverse/ward_fit.h"
#include "pipeline/recover_stages.h"

namespace lumiere {
namespace {

// Values rounded to 1e-6: materials.json is read by people too.
double Round(double x) { return std::round(x * 1e6) / 1e6; }

nlohmann::json Vec(const Eigen::Vector3d& v) { return {Round(v.x()), Round(v.y()), Round(v.z())}; }

nlohmann::json Rounded(const std::vector<double>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (double x : v) out.push_back(Round(x));
  return out;
}

// An object's verdict: each reason that makes it unreliable, in the order
// the checks run, joined as materials.json's `why`.
class Verdict {
 public:
  Verdict(nlohmann::json* entry, std::string why) : entry_(entry), why_(std::move(why)) {}
  void Unreliable(const std::string& reason) {
    (*entry_)["reliable"] = false;
    why_ = (why_.empty() ? "" : why_ + "; ") + reason;
  }
  const std::string& why() const { return why_; }

 private:
  nlohmann::json* entry_;
  std::string why_;
};

std::string Name(MaterialModel m) { return std::string(ModelName(m)); }

// The model of an object off the ladder. (A held object is on it: its rung
// was confirmed.)
MaterialModel ModelOff(ObjectRole role) {
  if (role == ObjectRole::kEmitter) return MaterialModel::kEmitter;
  if (role == ObjectRole::kUnobserved) return MaterialModel::kUnobserved;
  return MaterialModel::kDiffuse;
}

// The chosen rung's parameters, with their standard errors.
void RungParameters(const ObjectFit& f, const LadderObject& lo, const Rung& r, nlohmann::json& j) {
  const bool diffuse = r.kind == RungKind::kDiffuse;
  j["model"] = Name(r.model());
  j["rd"] = Vec(diffuse ? f.rd : r.rd);
  if (diffuse) j["rd_stderr"] = Vec(f.rd_stderr);
  if (!diffuse) j["rs"] = Vec(r.rs);
  if (r.kind == RungKind::kIsotropic) {
    j["alpha"] = Round(r.alpha);
    j["rs_stderr"] = Vec(r.rs_stderr);
    j["alpha_stderr"] = Round(r.alpha_stderr);
  }
  if (r.kind == RungKind::kAnisotropic) {
    j["alpha_x"] = Round(r.alpha);
    j["alpha_y"] = Round(r.alpha_y);
    j["direction"] = Vec(r.direction);
    j["rs_stderr"] = Vec(r.rs_stderr);
    j["alpha_x_stderr"] = Round(r.alpha_stderr);
    j["alpha_y_stderr"] = Round(r.alpha_y_stderr);
    j["direction_stderr_deg"] = Round(r.direction_stderr_deg);
  }
  if (const Rung* anisotropic = lo.Tried(RungKind::kAnisotropic)) {
    nlohmann::json curve = nlohmann::json::array();
    for (const auto& [angle, error] : anisotropic->angle_curve) curve.push_back({angle, Round(error)});
    j["angle_curve"] = curve;  // the anisotropy direction search: [degrees, error]
  }
  if (const std::string_view variant = NameOf(r.kind).variant; !variant.empty()) j["variant"] = variant;
}

// A rung's error as materials.json states it: a diffuse rung alone (nothing
// above it tried) has the diffuse recovery's error on all its usable pixels.
double StatedError(const ObjectFit& f, const LadderObject& lo, const Rung& r) {
  return r.kind == RungKind::kDiffuse && lo.rungs.size() == 1 ? f.error : r.error;
}

// Every rung tried, with its error, BIC and a glossy rung's own threshold.
nlohmann::json RungsTried(const ObjectFit& f, const LadderObject& lo) {
  nlohmann::json rungs = nlohmann::json::array();
  for (const Rung& t : lo.rungs) {
    nlohmann::json rj = {{"model", Name(t.model())}, {"error", Round(StatedError(f, lo, t))}};
    if (const std::string_view variant = NameOf(t.kind).variant; !variant.empty()) rj["variant"] = variant;
    if (lo.rungs.size() > 1) rj["bic"] = Round(t.bic);
    if (t.kind == RungKind::kDiffuseSpecular || t.kind == RungKind::kIsotropic ||
        t.kind == RungKind::kAnisotropic)
      rj["specular_peak"] = Round(t.peak);
    if (t.threshold > 0) rj["threshold"] = Round(t.threshold);  // a glossy rung's own (docs/ladder.md)
    rungs.push_back(rj);
  }
  return rungs;
}

// An object on the ladder: its rung, the ladder's figures, and a textured
// rung's map (to be written under maps/).
void LadderEntry(const ObjectFit& f, const LadderObject& lo, const std::string& name, nlohmann::json& j,
                 Verdict& verdict, ObjectsJson* out) {
  const Rung& r = lo.rungs[lo.chosen];
  RungParameters(f, lo, r, j);
  if (r.kind == RungKind::kTextured) {
    const std::string stem = SafeFileName(name, &out->stems);
    j["map"] = "maps/" + stem + "_rd.exr";
    j["map_png"] = "maps/" + stem + "_rd.png";
    j["texels"] = {r.texture->width, r.texture->height};
    j["texels_unseen"] = r.texture->width * r.texture->height - r.texture->seen;
    out->textured.push_back({name, stem, r.texture});
  }
  j["error"] = Round(StatedError(f, lo, r));
  j["threshold"] = Round(lo.threshold);
  j["noise"] = Round(lo.noise);
  j["rungs"] = RungsTried(f, lo);
  j["highlight_visible"] = lo.highlight_visible;
  if (!lo.untested.empty()) j["higher_rungs"] = lo.untested;
  if (!lo.overturned.empty()) j["ladder_note"] = lo.overturned;
  if (lo.mirror_error_ratio >= 0 && std::isfinite(lo.mirror_error_ratio))
    j["mirror_error_ratio"] = Round(lo.mirror_error_ratio);
  if (lo.mirror_term_rd_shift > 0) j["mirror_term_rd_shift"] = Round(lo.mirror_term_rd_shift);
  if (lo.lobe_rd_shift > 0) j["lobe_rd_shift"] = Round(lo.lobe_rd_shift), j["lobe_alpha"] = lo.lobe_alpha;
  if (lo.room_lobe_rd_shift > 0)
    j["room_lobe_rd_shift"] = Round(lo.room_lobe_rd_shift), j["room_lobe_alpha"] = lo.room_lobe_alpha;
  if (!lo.lookalike.empty()) verdict.Unreliable(lo.lookalike);
  // The kept rung's own threshold where it has one (the glossy rungs'), else the object's.
  const double threshold = r.threshold > 0 ? r.threshold : lo.threshold;
  if (!lo.confirmed)
    verdict.Unreliable(!lo.cut.empty()
                           ? lo.cut + " (kept: " + Name(r.model()) + ")"
                           : std::string("no rung tried explains its pixels within its threshold (kept: ") +
                                 Name(r.model()) + ", error " + std::to_string(r.error).substr(0, 5) +
                                 ", threshold " + std::to_string(threshold).substr(0, 5) + ")");
}

// The object's error in every diffuse pass of every round (-1, null in
// materials.json: not fitted in that pass), for materials.json and the report.
void ErrorHistory(const Recovery& result, size_t o, const std::string& name, nlohmann::json& j,
                  ObjectsJson* out) {
  std::vector<double> history;
  for (const std::vector<double>& pass : result.object_error_per_iteration)
    history.push_back(o < pass.size() ? pass[o] : -1.0);
  if (std::none_of(history.begin(), history.end(), [](double e) { return e >= 0; })) return;
  nlohmann::json h = nlohmann::json::array();
  for (double e : history) h.push_back(e >= 0 ? nlohmann::json(Round(e)) : nlohmann::json(nullptr));
  j["error_per_iteration"] = h;
  out->histories.emplace_back(name, std::move(history));
}

// A JPEG's DC steps, one per component.
nlohmann::json DcSteps(const JpegCoding& coding) {
  nlohmann::json steps = nlohmann::json::array();
  for (int c = 0; c < coding.components; ++c) steps.push_back(coding.dc_step[c]);
  return steps;
}

// What the photo's noise and response curve do to this rd, predicted from
// the photo (core/checks/radiometric_check.h); over the goal, it is not a
// measurement of the surface.
void RadiometricVerdict(const RecoverState& s, size_t o, nlohmann::json& j, Verdict& verdict) {
  const ObjectFit& f = s.result.diffuse.objects[o];
  const LadderObject& lo = s.result.ladder[o];
  const NoiseBias& noise = s.photo.noise;
  const CurveCheck& chain = s.checks.chain;
  const Eigen::Vector3d rd =
      lo.chosen >= 0 && lo.rungs[lo.chosen].kind != RungKind::kDiffuse ? lo.rungs[lo.chosen].rd : f.rd;
  const CodeStatistics& stats = noise.objects[o];
  const double noise_error = NoiseRdError(stats, rd);
  const double curve_error = CurveRdError(chain, rd);
  j["radiometric_check"] = {{"noise_codes", Round(s.photo.Codes(stats.sigma))},
                            {"noise_bias", Vec(stats.noise_bias)},
                            {"noise_rd_error", Round(noise_error)},
                            {"curve_rd_error", Round(curve_error)}};
  const double goal = s.settings.recovery.max_paper_error;
  if (s.photo.coding && s.photo.coding->colour != JpegCoding::Colour::kOther && noise.measured) {
    const double coding_error = CodingRdError(stats, *s.photo.coding, rd);
    j["radiometric_check"]["coding_rd_error"] = Round(coding_error);
    if (coding_error > goal)
      verdict.Unreliable("the JPEG's quantisation (DC steps " + DcSteps(*s.photo.coding).dump() +
                         ") keeps a block's mean only to within half a step: this object's rd to within " +
                         Significant(coding_error, 2) + ", over " + Significant(goal, 2) +
                         " (a higher JPEG quality, or PNG, would fix it)");
  }
  if (noise.measured && noise_error > goal)
    verdict.Unreliable("the photo's noise (" + Significant(s.photo.Codes(stats.sigma), 3) +
                       " codes) through its response curve, clipped and with saturated codes dropped, moves "
                       "this object's mean by " +
                       Significant(100 * stats.noise_bias.mean(), 2) + "%: an rd error of about " +
                       Significant(noise_error, 2) + ", over " + Significant(goal, 2));
  if (curve_error > goal)
    verdict.Unreliable(
        "the tags' paper shows the photo's values off linear in radiance (its black cells at " +
        Significant(s.checks.paper.ratio, 4) + " x the white cells' scale, where the noise explains " +
        Significant(chain.noise_ratio, 4) + ": a wrong response curve, or a spoiled image); " +
        Significant(100 * chain.relative_error, 2) + "% of this object's rd is " +
        Significant(curve_error, 2) + ", over " + Significant(goal, 2));
}

// Where the tags' paper gives the exposure scale: how far the scale is
// uncertain for lack of agreement between the tags (the standard error of
// the mean of their own scales, relative), and what that makes of this
// object's rd (its largest channel); over the paper's rd goal
// (max_paper_error), unreliable. Two tags at least; one cannot disagree.
void ScaleVerdict(const RecoverState& s, size_t o, Verdict& verdict) {
  const ObjectFit& f = s.result.diffuse.objects[o];
  if (s.photo.photo.scale_known || f.role == ObjectRole::kUnobserved || f.role == ObjectRole::kEmitter)
    return;
  std::vector<double> scales;  // the tags that see light (a tag the model lights not at all has none)
  for (const auto& [id, scale] : s.result.diffuse.scale_per_tag)
    if (scale > 0 && std::isfinite(scale)) scales.push_back(scale);
  if (scales.size() < 2) return;
  double mean = 0, squares = 0;
  for (double scale : scales) mean += scale / double(scales.size());
  for (double scale : scales) squares += std::pow(scale / mean - 1, 2);
  const double n = double(scales.size());
  const double relative = std::sqrt(squares / (n - 1) / n);
  // The reflectances it reports: the chosen rung's rd and rs.
  const LadderObject& lo = s.result.ladder[o];
  const Rung* chosen = lo.Chosen();
  const double largest = chosen ? std::max(chosen->rd.maxCoeff(), chosen->rs.maxCoeff()) : f.rd.maxCoeff();
  const double rd_error = relative * largest;
  if (rd_error > s.settings.recovery.max_paper_error)
    verdict.Unreliable("the tags' paper gives exposure scales that disagree (their mean uncertain by " +
                       Significant(100 * relative, 2) + "% over " + std::to_string(scales.size()) +
                       " tags): this object's reflectance is uncertain by " + Significant(rd_error, 2) +
                       ", over " + Significant(s.settings.recovery.max_paper_error, 2) +
                       " (a tag in a shadow or a reflection the model misses, or a moved tag)");
}

// The checks after recovery that can make an observed object unreliable
// (docs/stability.md): the tags' paper, the photo's edges, clipped
// highlights, the unobserved objects' light, noise and the response curve.
void PhotoVerdicts(const RecoverState& s, size_t o, nlohmann::json& j, Verdict& verdict) {
  const ObjectFit& f = s.result.diffuse.objects[o];
  const RecoveryChecks& checks = s.checks;
  const EdgeAlignment& edges = s.photo.edges;
  if (checks.paper_wrong && f.role != ObjectRole::kUnobserved && f.role != ObjectRole::kEmitter)
    verdict.Unreliable(checks.paper_why);
  if (s.photo.edges_off && f.role != ObjectRole::kUnobserved) {
    std::ostringstream text;
    text << std::setprecision(2) << "the photo's edges lie " << (edges.at_window ? "at least " : "")
         << edges.Offset() << " px from the model's (" << edges.dx << ", " << edges.dy
         << "), more than the usable pixels' " << s.reg.mask_radius
         << " px margin from the contours: the pose or the model is off, and its pixels "
         << "mix with its neighbours'";
    verdict.Unreliable(text.str());
  }
  if (checks.clipped_above[o] > 0) j["clipped_above_diffuse_pixels"] = checks.clipped_above[o];
  if (checks.clipped_above[o] >= s.settings.recovery.min_pixels)
    verdict.Unreliable(
        "the photo is saturated on " + std::to_string(checks.clipped_above[o]) +
        " of its pixels where the diffuse rung predicts less than the clipped value by more than "
        "its threshold: light it cannot explain (a clipped highlight), on pixels that cannot be "
        "fitted");
  if (checks.clipped_highlight[o] > 0) {
    j["clipped_highlight_pixels"] = checks.clipped_highlight[o];
    verdict.Unreliable("the photo is saturated on " + std::to_string(checks.clipped_highlight[o]) +
                       " of its pixels whose mirror direction sees a lamp, at more than " +
                       Significant(1 / kClippedHighlight, 2) +
                       " times what the diffuse rung predicts there: a clipped highlight, the lamp reflected "
                       "(glossy or a mirror, its rd holding light it reflects), on pixels that cannot be "
                       "fitted (a shorter exposure would show them)");
  }
  const UnobservedSensitivity& unobserved = checks.unobserved;
  if (unobserved.measured && f.role == ObjectRole::kDiffuse) {
    j["unobserved_rd_error"] = Round(unobserved.rd_error[o]);
    if (o < unobserved.largest_source.size() && unobserved.largest_source[o] >= 0)
      j["unobserved_light_from"] = s.bundle.scene.objects[unobserved.largest_source[o]].name;
    if (unobserved.rd_error[o] > s.settings.recovery.max_paper_error) {
      std::ostringstream text;
      text << std::setprecision(2);
      if (unobserved.fit_at_bound)
        text << "the tags' paper fits the unobserved objects' rd only to a bound of rd (0 or 0.95), so it "
                "does "
                "not check their light: moved by the observed objects' spread (";
      else
        text << (unobserved.paper_scale ? "the tags' paper sets the exposure scale but cannot also check"
                                        : "no tags' paper is seen to check")
             << " the light of the unobserved objects, whose rd is a guess (the observed objects' mean): "
             << "moved by their spread (";
      text << unobserved.spread.mean() << "), this rd moves by " << unobserved.rd_error[o] << ", over "
           << s.settings.recovery.max_paper_error;
      if (j.contains("unobserved_light_from"))
        text << " (most through " << j["unobserved_light_from"].get<std::string>()
             << ": a photo that shows it would fix it)";
      verdict.Unreliable(text.str());
    }
  }
  if (f.role != ObjectRole::kUnobserved && f.role != ObjectRole::kEmitter &&
      o < s.photo.noise.objects.size() && s.photo.noise.objects[o].pixels > 0)
    RadiometricVerdict(s, o, j, verdict);
  ScaleVerdict(s, o, verdict);
}

// Why the pose spoils every object's measurements ("" where it does not):
// the note that made the registration unreliable (an RMS over 1 px, or a
// pose the tags fix poorly), not whichever note came last.
std::string RegistrationDoubt(const BundleRegistration& reg) {
  const Registration& r = reg.registration;
  if (r.reliable) return "";
  for (auto note = r.notes.rbegin(); note != r.notes.rend(); ++note)
    if (note->find("unreliable") != std::string::npos) return *note;
  return "see registration.json";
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

// materials.json's `rays`: the rays traced per stage (writing the outputs
// traces none), and their total.
nlohmann::json RaysJson(const std::vector<ReportStage>& stages) {
  nlohmann::json per_stage = nlohmann::json::object();
  uint64_t total = 0;
  for (const ReportStage& s : stages) per_stage[s.key] = s.rays, total += s.rays;
  return {{"total", total}, {"per_stage", per_stage}};
}

}  // namespace

// The fitted parameters of `j` that lie on a bound of their fit (within
// kAtBoundTolerance): rd and rs per channel at 0 or 1, a Ward alpha at
// kWardAlphaMin or kWardAlphaMax.
constexpr double kAtBoundTolerance = 5e-4;
nlohmann::json AtBounds(const nlohmann::json& j) {
  nlohmann::json out = nlohmann::json::array();
  const std::string model = j["model"];
  auto check = [&](const std::string& what, double v, double lo, double hi) {
    if (v <= lo + kAtBoundTolerance) out.push_back(what + " = " + Significant(lo, 3) + " (its lower bound)");
    if (v >= hi - kAtBoundTolerance) out.push_back(what + " = " + Significant(hi, 3) + " (its upper bound)");
  };
  static const char* const kChannel[3] = {"red", "green", "blue"};
  // rd is fitted by the diffuse and glossy rungs (a textured object's is its
  // map's mean), rs by the specular and glossy ones.
  const bool glossy = model == "diffuse_specular" || model == "isotropic" || model == "anisotropic";
  const bool fitted[2] = {model == "diffuse" || glossy, model == "specular" || glossy};
  for (int k = 0; k < 2; ++k) {
    const char* key = k == 0 ? "rd" : "rs";
    if (!fitted[k] || !j.contains(key)) continue;
    for (int c = 0; c < 3; ++c) check(std::string(key) + " " + kChannel[c], j[key][c].get<double>(), 0, 1);
  }
  for (const char* key : {"alpha", "alpha_x", "alpha_y"})
    if (j.contains(key)) check(key, j[key].get<double>(), kWardAlphaMin, kWardAlphaMax);
  return out;
}

ObjectsJson MaterialsObjects(const RecoverState& s) {
  ObjectsJson out;
  const BundleRegistration& reg = s.reg;
  for (size_t o = 0; o < s.bundle.scene.objects.size(); ++o) {
    const std::string& name = s.bundle.scene.objects[o].name;
    const ObjectFit& f = s.result.diffuse.objects[o];
    const LadderObject& lo = s.result.ladder[o];
    const bool on_ladder = f.role != ObjectRole::kEmitter && lo.chosen >= 0;
    const MaterialModel model = on_ladder ? lo.rungs[lo.chosen].model() : ModelOff(f.role);
    nlohmann::json j = {{"model", Name(model)}, {"pixels", f.pixels}, {"reliable", f.reliable}};
    if (f.pixels_through_mirror > 0) j["pixels_through_mirror"] = f.pixels_through_mirror;
    if (!s.bundle.scene.objects[o].turned_lines.empty())
      j["faces_turned"] = s.bundle.scene.objects[o].turned_lines;
    if (reg.seen_from_behind[o] > 0) j["pixels_seen_from_behind"] = reg.seen_from_behind[o];
    Verdict verdict(&j, f.why);
    if (f.role == ObjectRole::kEmitter) {
      j["Ke"] = Vec(f.Ke);
      j["Ke_source"] = s.bundle.scene.ObjectKeUnknown(s.bundle.scene.objects[o])
                           ? "fitted to the photo (the scene file gives Ke -1 -1 -1)"
                           : "the scene file (the model's value, not measured)";
    } else if (on_ladder) {
      LadderEntry(f, lo, name, j, verdict, &out);
    } else {
      j["rd"] = Vec(f.rd);
      if (f.role == ObjectRole::kDiffuse) {  // observed only through mirrors: not on the ladder
        j["rd_stderr"] = Vec(f.rd_stderr);
        j["error"] = Round(f.error);
        j["through_mirror_rd_error"] = Round(f.through_mirror_rd_error);
        if (f.through_mirror_rd_error > s.settings.recovery.max_paper_error)
          verdict.Unreliable(
              "seen only through mirrors, whose fits leave its light uncertain: its rd may be off by " +
              Significant(f.through_mirror_rd_error, 2) + ", over " +
              Significant(s.settings.recovery.max_paper_error, 2) +
              " (the mirrors' relative errors over the share of their light that is the reflection)");
      }
    }
    ErrorHistory(s.result, o, name, j, &out);
    PhotoVerdicts(s, o, j, verdict);
    if (f.role != ObjectRole::kEmitter && f.role != ObjectRole::kUnobserved)
      if (nlohmann::json bounds = AtBounds(j); !bounds.empty()) j["at_bound"] = bounds;
    if (o < reg.object_sigma_px.size() && std::isfinite(reg.object_sigma_px[o]))
      j["projection_sigma_px"] = Round(reg.object_sigma_px[o]);
    if (const std::string doubt = RegistrationDoubt(reg);
        !doubt.empty() && f.role != ObjectRole::kUnobserved) {
      // Every measurement goes through the pose: a poor one spoils them all.
      j["reliable"] = false;
      j["why"] = (verdict.why().empty() ? "" : verdict.why() + "; ") + "the registration is unreliable (" +
                 doubt + ")";
    } else if (!verdict.why().empty()) {
      j["why"] = verdict.why();
    }
    out.verdicts.push_back({name, model, j["reliable"].get<bool>(),
                            j.contains("why") ? j["why"].get<std::string>() : std::string()});
    out.objects[name] = j;
  }
  return out;
}

nlohmann::json MaterialsDocument(const RecoverState& s, const nlohmann::json& objects) {
  const RecoverRequest& settings = s.settings;
  const Frame& frame = s.bundle.frames[s.photo.frame];
  const DiffuseRecovery& recovery = s.result.diffuse;
  const PaperCheck& paper_check = s.checks.paper;
  const EdgeAlignment& edges = s.photo.edges;
  const NoiseBias& noise = s.photo.noise;
  const CurveCheck& chain = s.checks.chain;
  const Recovery& result = s.result;
  return {
      {"lumiere",
       {{"version", kLumiereVersion},
        {"bundle", settings.bundle},
        {"frame", frame.file},
        {"options",
         {{"element_size_m", settings.forward.radiosity.mesh.element_size},
          {"max_iterations", settings.recovery.max_iterations},
          {"min_pixels", settings.recovery.min_pixels}}},
        {"iterations", recovery.iterations},
        {"photometric_scale", PhotometricJson(s.photo.photo.scale_known, frame, recovery, s.photo.reference)},
        {"radiometry",
         {{"response", frame.response->Name()},
          {"black_level", frame.black_level.value_or(0.0)},
          {"flat_field", frame.flat_field ? nlohmann::json(*frame.flat_field) : nlohmann::json(nullptr)},
          {"bracket", s.photo.bracket_used},
          {"jpeg_block_pixels_dropped", s.jpeg_dropped},
          {"jpeg_dc_steps", s.photo.coding ? DcSteps(*s.photo.coding) : nlohmann::json(nullptr)}}},
        {"paper_check",
         {{"measured", paper_check.measured},
          {"white_pixels", paper_check.white_pixels},
          {"black_pixels", paper_check.black_pixels},
          {"white_radiance", Round(paper_check.white_radiance)},
          {"black_radiance", Round(paper_check.black_radiance)},
          {"ratio", Round(paper_check.ratio)},
          {"ratio_stderr", Round(paper_check.ratio_stderr)},
          {"rd_error", Round(paper_check.Error())},
          {"max_rd_error", settings.recovery.max_paper_error},
          {"passed", !s.checks.paper_wrong}}},
        {"edge_alignment",
         {{"measured", edges.measured},
          {"dx_px", Round(edges.dx)},
          {"dy_px", Round(edges.dy)},
          {"at_window", edges.at_window},
          {"contour_pairs", edges.contour_pairs},
          {"contrast_gain", Round(edges.contrast_gain)},
          {"max_offset_px", s.reg.mask_radius},
          {"passed", !s.photo.edges_off}}},
        {"radiometric_check",
         {{"noise_measured", noise.measured},
          {"noise_codes", Round(s.photo.Codes(noise.sigma))},
          {"curve_measured", chain.measured},
          {"noise_ratio", Round(chain.noise_ratio)},
          {"relative_error", Round(chain.relative_error)},
          {"max_rd_error", settings.recovery.max_paper_error}}},
        {"ladder",
         {{"rungs",
           {"diffuse", "specular (perfect, imperfect)", "diffuse_specular", "isotropic", "anisotropic",
            "textured"}},
          {"bias", Round(result.bias)},
          {"bias_source", result.bias_source},
          {"threshold_factor", settings.ladder.threshold_factor},
          {"rounds", result.rounds}}},
        {"convergence",
         {{"error_per_iteration", Rounded(result.error_per_iteration)}, {"round_start", result.round_start}}},
        {"rays", RaysJson(s.stages)},
        {"budget", s.budget.json}}},
      {"objects", objects}};
}

}  // namespace lumiere
