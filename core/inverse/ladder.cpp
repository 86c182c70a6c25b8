#include "core/inverse/ladder.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "core/base/error.h"
#include "core/base/format.h"
#include "core/base/seconds.h"
#include "core/inverse/climb.h"
#include "core/inverse/rung_fit.h"
#include "core/inverse/texture.h"

namespace lumiere {

RungName NameOf(RungKind kind) {
  switch (kind) {
    case RungKind::kDiffuse:
      return {MaterialModel::kDiffuse, ""};
    case RungKind::kPerfectMirror:
      return {MaterialModel::kSpecular, "perfect"};
    case RungKind::kImperfectMirror:
      return {MaterialModel::kSpecular, "imperfect"};
    case RungKind::kDiffuseSpecular:
      return {MaterialModel::kDiffuseSpecular, ""};
    case RungKind::kIsotropic:
      return {MaterialModel::kIsotropic, ""};
    case RungKind::kAnisotropic:
      return {MaterialModel::kAnisotropic, ""};
    case RungKind::kTextured:
      return {MaterialModel::kTextured, ""};
  }
  return {MaterialModel::kDiffuse, ""};  // not reached: every kind is above
}

const Rung* LadderObject::Tried(RungKind kind) const {
  for (const Rung& r : rungs)
    if (r.kind == kind) return &r;
  return nullptr;
}

void LadderOptions::Check() const {
  if (!(threshold_factor >= 1)) throw std::invalid_argument("the ladder's threshold factor must be >= 1");
  if (!(default_bias > 0 && default_bias < 1))
    throw std::invalid_argument("the ladder's default bias must be in (0, 1)");
  if (!(min_mirror_rs > 0 && min_mirror_rs <= 1))
    throw std::invalid_argument("min mirror rs must be in (0, 1]");
  if (!(seconds >= 0)) throw std::invalid_argument("the ladder's seconds must be >= 0");
  specular.Check();
}

namespace {

// The most pixels of one object that the check for a better mirror takes
// (RecoverMaterials): every 4th up to 131,072 usable pixels, as in a 640 x
// 480 photo; fewer at higher resolutions, where the sample's view would
// otherwise be the largest thing recover holds.
constexpr size_t kOverturnSample = 32768;

// A diffuse object whose imperfect mirror's error beyond the noise (on the
// mirror check's sample) is under this multiple of its diffuse error beyond
// the noise is a lookalike (NoteLookalikes): unreliable. Chosen on the
// randomised family's 40 tuning rooms (docs/ladder.md, "Lookalikes"): at 2
// it flags 22 objects that came out wrong and one that came out right; at
// 1.7, 18 and 1; at 2.5, 25 and 3.
constexpr double kMirrorLookalike = 2.0;

// An object left diffuse is unreliable where diffuse + mirror, fitted on the
// mirror check's sample with a plausible rs, beats diffuse by BIC and puts rd
// more than this away from diffuse's (NoteLookalikes). Chosen on the
// randomised family's 60 tuning rooms (docs/ladder.md, "Choosing a rung": a
// diffuse + mirror account): at
// 0.12 it flags 7 objects that came out wrong and reliable and 1 right one;
// at 0.1, 11 and 4; at 0.08, 13 and 7.
constexpr double kMirrorTermShift = 0.12;

// The most pixels of one object the lobe check takes (CheckLobe): all of a
// small object's, whose highlight may be a few pixels; every n-th of a wall's.
constexpr size_t kLobeSample = 4096;
// Its glossy samples (k, k^2 per emitter triangle): a test, not a fit.
constexpr int kLobeGlossy = 3;
// The room's light through the lobe (LobeRadiance) on at most this many of
// those pixels, with n x n rays per pixel and roughness.
constexpr size_t kRoomLobeSample = 1024;
constexpr int kRoomLobeRays = 4;
// An object left diffuse is unreliable where the lamps' and the room's light
// through a plausible Ward lobe beats diffuse by BIC and puts rd more than
// kRoomLobeShift from diffuse's, at a roughness under kRoomLobeMaxAlpha
// (NoteLookalikes): through the broadest lobe tried (0.4) the room's light
// is nearly uniform, and trades with rd as the diffuse light does. Chosen on
// the randomised family's 120 tuning rooms (docs/ladder.md, "The room through
// a lobe"):
// at 0.06 it flags 33 objects that came out reliable but wrong and 7 right
// ones; at 0.05, 34 and 13; at 0.08, 31 and 5; with the 0.4 lobes too, 37
// and 18.
constexpr double kRoomLobeShift = 0.06;
constexpr double kRoomLobeMaxAlpha = 0.3;

using Clock = SteadyClock;

// A relative error beyond the noise's, in quadrature.
double BeyondNoise(double error, double noise) {
  return std::sqrt(std::max(error * error - noise * noise, 0.0));
}

// The glossy sample counts a time limit chooses from (k, k^2 per emitter
// triangle), most first; the pilot climbs at the last but one (k = 2).
constexpr int kGlossyChoices[] = {6, 5, 4, 3, 2, 1};
constexpr int kPilotGlossy = 2;

// The image pixels of `wanted` that `view` lacks (`pixels`: the image's count).
std::vector<size_t> NotInView(const SpecularView& view, const std::vector<size_t>& wanted, size_t pixels) {
  std::vector<uint8_t> in_view(pixels, 0);
  for (size_t i : view.pixels) in_view[i] = 1;
  std::vector<size_t> out;
  for (size_t i : wanted)
    if (!in_view[i]) out.push_back(i);
  return out;
}

bool IsMirror(const Rung& r, double min_rs) {
  const MaterialModel m = r.model();
  return (m == MaterialModel::kSpecular || m == MaterialModel::kDiffuseSpecular) && r.rs.minCoeff() >= min_rs;
}

// The relative L1 error left on the tags' paper after its own
// least-squares scale: the forward model's error in shape across the view
// (a global scale error is absorbed by every object's rd alike, so it does
// not count). -1 where the paper has no radiance.
double PaperError(const PhotometricReference& paper, const DiffuseRecovery& diffuse) {
  double la = 0, aa = 0;
  for (size_t k = 0; k < paper.pixels.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const size_t i = paper.pixels[k];
      const double p = paper.albedo[k] * double(diffuse.final.pixel_irradiance[i][c]) / M_PI;
      la += diffuse.radiance.pixels[3 * i + c] * p, aa += p * p;
    }
  const double s = aa > 0 ? la / aa : 1.0;
  double diff = 0, sum = 0;
  for (size_t k = 0; k < paper.pixels.size(); ++k) {
    const size_t i = paper.pixels[k];
    for (int c = 0; c < 3; ++c) {
      const double L = diffuse.radiance.pixels[3 * i + c];
      diff += std::abs(L - s * paper.albedo[k] * double(diffuse.final.pixel_irradiance[i][c]) / M_PI);
      sum += L;
    }
  }
  return sum > 0 ? diff / sum : -1.0;
}

// One run of RecoverMaterials: the inputs, what the rounds share (the
// candidates, their view, the time limit's plan) and the result, with one
// method per step (header comment, "Rounds").
class LadderRun {
 public:
  LadderRun(const ForwardModel& forward, const Image& photo, const std::vector<uint8_t>& usable,
            const DiffuseRecoveryOptions& diffuse_options, const LadderOptions& options,
            const PhotometricReference* reference, const Progress& progress,
            const PhotometricReference* paper)
      : forward_(forward),
        photo_(photo),
        usable_(usable),
        diffuse_options_(diffuse_options),
        options_(options),
        reference_(reference),
        progress_(progress),
        paper_(paper),
        scene_(forward.scene()),
        g_(forward.pixels()),
        objects_(scene_.objects.size()),
        pixels_(g_.object.size()),
        started_(Clock::now()),
        specular_(options.specular) {}

  Recovery Run() {
    Progress first;
    if (progress_) first = [this](double f) { return progress_(0.4 * f); };
    out_.diffuse =
        RecoverDiffuse(forward_, photo_, usable_, diffuse_options_, reference_, first, nullptr, paper_);
    diffuse_s_ = SecondsSince(started_);
    KeepHistory();
    out_.ladder.resize(objects_);
    MeasureBias();
    Thresholds();
    first_round_ = out_.diffuse.objects;
    for (int round = 1; round <= 3; ++round)
      if (!Round(round)) break;
    CheckLobes();
    ClimbRoomLobes();
    NoteUntestable();
    NoteLookalikes();
    SyntheticImage();
    return std::move(out_);
  }

 private:
  double Left() const { return options_.seconds - SecondsSince(started_); }

  // The last diffuse recovery's errors, appended to the rounds' history.
  void KeepHistory() {
    out_.round_start.push_back(int(out_.error_per_iteration.size()));
    const DiffuseRecovery& d = out_.diffuse;
    out_.error_per_iteration.insert(out_.error_per_iteration.end(), d.error_per_iteration.begin(),
                                    d.error_per_iteration.end());
    out_.object_error_per_iteration.insert(out_.object_error_per_iteration.end(),
                                           d.object_error_per_iteration.begin(),
                                           d.object_error_per_iteration.end());
  }

  // The forward model's bias where the answer is known: the tags' paper.
  void MeasureBias() {
    out_.bias = options_.default_bias;
    out_.bias_source = "default (no paper of known albedo seen)";
    const bool has_paper = paper_ && !paper_->pixels.empty() && paper_->emission.empty();
    if (has_paper && PaperError(*paper_, out_.diffuse) >= 0) {
      out_.bias = PaperError(*paper_, out_.diffuse);
      out_.bias_source = "the tags' paper (" + std::to_string(paper_->pixels.size()) + " pixels)";
    }
  }

  // Each diffuse object's usable pixels, texture frame, noise and threshold;
  // those over their threshold are the ladder's candidates.
  void Thresholds() {
    const Image& radiance = out_.diffuse.radiance;
    members_.assign(objects_, {});
    for (size_t i = 0; i < pixels_; ++i)
      if (usable_[i] && g_.object[i] >= 0 && g_.element[i] >= 0 && g_.front[i])
        members_[g_.object[i]].push_back(i);
    frames_.assign(objects_, std::nullopt);
    no_frame_.assign(objects_, "");
    for (size_t o = 0; o < objects_; ++o)
      frames_[o] = MakeTextureFrame(scene_, int(o), forward_.camera(), forward_.cam_from_world(),
                                    members_[o].size(), &no_frame_[o]);
    sigma_.assign(objects_, 0);
    curved_noise_.assign(objects_, 0);
    candidate_.assign(objects_, false);
    climbed_.assign(objects_, false);
    for (size_t o = 0; o < objects_; ++o) {
      LadderObject& lo = out_.ladder[o];
      const ObjectFit& f = out_.diffuse.objects[o];
      if (f.role != ObjectRole::kDiffuse) continue;
      lo.noise =
          NoiseError(radiance, members_[o], g_.object, int(o), g_.width, &sigma_[o], &curved_noise_[o]);
      lo.threshold = options_.threshold_factor * std::max(lo.noise, out_.bias);
      Rung diffuse;
      diffuse.kind = RungKind::kDiffuse, diffuse.parameters = 3, diffuse.rd = f.rd, diffuse.error = f.error;
      lo.rungs = {diffuse};
      lo.chosen = 0;
      lo.confirmed = f.error <= lo.threshold;
      if (!lo.confirmed) Candidate(o);
    }
  }

  void Candidate(size_t o) {
    candidate_[o] = true;
    candidates_pixels_.insert(candidates_pixels_.end(), members_[o].begin(), members_[o].end());
  }

  // As few parameters, a better fit: an object that diffuse explains within
  // its threshold but a mirror explains better (perfect: no parameter;
  // imperfect: three, as many as diffuse) goes on up the ladder. Checked on
  // every 4th usable pixel (every n-th, so that at most kOverturnSample are
  // taken: two mean L1 errors compared, a few thousand pixels tell them
  // apart), where the mirror direction sees something known; after each
  // round, since what a mirror shows may have become known then. One object
  // at a time: its view and data are all that is held (a view of every
  // object's sample was most of recover's peak memory). The same sample
  // gives the lookalike figures (LadderObject::mirror_error_ratio and
  // mirror_term_rd_shift, NoteLookalikes). True when an object joined the
  // candidates.
  bool Overturn() {
    bool added = false;
    SpecularOptions mirror_only = options_.specular;
    mirror_only.glossy = false;
    for (size_t o = 0; o < objects_; ++o) {
      if (candidate_[o] || out_.diffuse.objects[o].role != ObjectRole::kDiffuse || !out_.ladder[o].confirmed)
        continue;
      out_.ladder[o].mirror_error_ratio = -1;  // this round's check, or none
      out_.ladder[o].mirror_term_rd_shift = -1;
      std::vector<size_t> sample;
      const size_t stride = std::max<size_t>(4, (members_[o].size() + kOverturnSample - 1) / kOverturnSample);
      for (size_t j = 0; j < members_[o].size(); j += stride) sample.push_back(members_[o][j]);
      if (sample.empty()) continue;
      const SpecularView mv = ComputeSpecularView(forward_, sample, mirror_only);
      ObjectData k = std::move(Gather(forward_, mv, out_.diffuse, objects_, frames_)[o]);
      // Where too few of them see something known, the lookalike test alone
      // (not the climb) takes them all: what they reflect is lit by the
      // solution, its rd a guess whose scale rs takes up.
      const bool known =
          size_t(std::count(k.known.begin(), k.known.end(), uint8_t(1))) >= diffuse_options_.min_pixels / 4;
      if (known) k.KeepKnown();
      if (k.L.size() < diffuse_options_.min_pixels / 4) continue;
      // rd refitted on the sample as rs is (the same L1 fit): the
      // recovery's rd, fitted by least squares on all the object's pixels,
      // would lose to any fit of the sample's own.
      const Eigen::Vector3d rd = FitDiffuse(k);
      const Scores diffuse = Score(k, [&](size_t j) { return Eigen::Vector3d(rd.cwiseProduct(k.S[j])); });
      const Eigen::Vector3d rs = FitMirror(k);
      const Scores mirror = Score(k, [&](size_t j) { return Eigen::Vector3d(rs.cwiseProduct(k.R[j])); });
      LadderObject& lo = out_.ladder[o];
      // Each error beyond the noise's (in quadrature: noise alone brings the
      // two together, a noisy photo's walls at 0.30 and 0.40); both within
      // the noise: 1, the two alike.
      const double d = BeyondNoise(diffuse.error, lo.noise), m = BeyondNoise(mirror.error, lo.noise);
      lo.mirror_error_ratio = d > 0 ? m / d : (m > 0 ? std::numeric_limits<double>::infinity() : 1.0);
      // Diffuse + mirror on the same sample: how far rd would move where a
      // plausible mirror term beats diffuse by BIC (NoteLookalikes).
      Scores two;
      const Rung both = DiffuseMirrorRung(k, &two);
      const size_t n = 3 * k.L.size();
      lo.mirror_term_rd_shift =
          Bic(two.sad, n, both.parameters) < Bic(diffuse.sad, n, 3) && Implausible(both).empty()
              ? (both.rd - rd).cwiseAbs().maxCoeff()
              : 0.0;
      if (known && mirror.error < diffuse.error) {
        lo.confirmed = false;
        lo.overturned =
            "diffuse was within the threshold, but a mirror explains its pixels better with as many "
            "parameters (error " +
            std::to_string(mirror.error).substr(0, 5) + " vs " + std::to_string(diffuse.error).substr(0, 5) +
            " where what it reflects is known)";
        Candidate(o);
        added = true;
      }
    }
    return added;
  }

  // The lobe check (CheckLobe) of every object left diffuse and confirmed,
  // after the rounds, on the last diffuse solution: it changes verdicts, not
  // rungs. Under a time limit, only while time is left, the objects it
  // leaves out named in the plan.
  void CheckLobes() {
    size_t left_out = 0;
    for (size_t o = 0; o < objects_; ++o) {
      const LadderObject& lo = out_.ladder[o];
      if (out_.diffuse.objects[o].role != ObjectRole::kDiffuse || lo.chosen != 0 || !lo.confirmed) continue;
      if (options_.seconds > 0 && Left() <= 0)
        ++left_out;
      else
        CheckLobe(o);
    }
    if (left_out > 0)
      out_.plan.skipped.push_back("the lobe check of " + std::to_string(left_out) +
                                  " object(s) left diffuse (no time was left)");
  }

  // The objects left diffuse whose lobe check with the room's light
  // (room_lobe_rd_shift over kRoomLobeShift, at an alpha under
  // kRoomLobeMaxAlpha) found a lobe climb, on the last diffuse solution,
  // their Ward rungs with the room's light through the lobe. Under a time
  // limit, only while time is left.
  void ClimbRoomLobes() {
    std::vector<size_t> joined, rising;
    std::vector<LadderObject> before;  // the rising objects' ladders, as they were
    size_t left_out = 0;
    for (size_t o = 0; o < objects_; ++o) {
      LadderObject& lo = out_.ladder[o];
      if (candidate_[o] || out_.diffuse.objects[o].role != ObjectRole::kDiffuse || lo.chosen != 0 ||
          !lo.confirmed ||
          !(lo.room_lobe_rd_shift > kRoomLobeShift && lo.room_lobe_alpha < kRoomLobeMaxAlpha))
        continue;
      if (options_.seconds > 0 && Left() <= 0) {
        ++left_out;
        continue;
      }
      before.push_back(lo);
      lo.confirmed = false;
      lo.overturned =
          "diffuse was within the threshold, but the lamps' and the room's light through a Ward lobe "
          "explains its pixels better (rd " +
          Significant(lo.room_lobe_rd_shift, 2) + " from diffuse's)";
      Candidate(o);
      rising.push_back(o);
      joined.insert(joined.end(), members_[o].begin(), members_[o].end());
    }
    if (left_out > 0)
      out_.plan.skipped.push_back(
          "the climb of " + std::to_string(left_out) +
          " object(s) whose lobe check with the room's light found a lobe (no time was left)");
    if (joined.empty()) return;
    AppendSpecularView(&view_, ComputeSpecularView(forward_, NotInView(view_, joined, pixels_), specular_));
    // Only these climb: the rounds' candidates keep their fits (a climb
    // the time limit skipped leaves them not climbed).
    const std::vector<bool> was_climbed = climbed_;
    climbed_.assign(objects_, true);
    for (size_t o : rising) climbed_[o] = false;
    const std::vector<size_t> climbed = ClimbInto(view_, out_.diffuse, &out_.ladder);
    climbed_ = was_climbed;
    for (size_t o : climbed) climbed_[o] = true;
    for (size_t r = 0; r < rising.size(); ++r) {
      const size_t o = rising[r];
      // Only a lobe or a mirror is taken from this climb: a diffuse + mirror
      // account of such an object stands for the room's light through a
      // lobe without its blur, a texture bakes it in (docs/ladder.md). What
      // is taken is unreliable: diffuse explained the pixels too, and the
      // fit was not refined by a round of its own.
      LadderObject& lo = out_.ladder[o];
      const Rung* chosen = lo.Chosen();
      if (!chosen ||
          !(chosen->kind == RungKind::kIsotropic || chosen->kind == RungKind::kAnisotropic ||
            chosen->kind == RungKind::kPerfectMirror || chosen->kind == RungKind::kImperfectMirror)) {
        lo = before[r];
        candidate_[o] = false;
      } else {
        const RungName name = NameOf(chosen->kind);
        lo.lookalike = "diffuse explained its pixels within the threshold too; the " +
                       std::string(name.variant.empty() ? ModelName(name.model) : name.variant) +
                       (name.variant.empty() ? "" : " mirror") +
                       " rung, which explains them better, was climbed to after the rounds (the room's light "
                       "through a Ward lobe found it), on the last diffuse solution";
      }
    }
  }

  // A highlight off the mirror ray: whether the lamps' light through a
  // plausible Ward lobe explains an object left diffuse better than diffuse
  // (FindLobe, on its usable pixels, every n-th past kLobeSample), and how
  // far the lobe's rd is from diffuse's refitted on the same pixels
  // (LadderObject::lobe_rd_shift; NoteLookalikes flags it); and the same
  // with the room's light through the lobe (room_lobe_rd_shift, which
  // ClimbRoomLobes climbs). The lamps' lobe alone is not a reason to climb:
  // the Ward rungs' fits on such objects (a few hundred pixels, the
  // highlight a few) came out further off than diffuse on the tuning rooms
  // (docs/ladder.md).
  void CheckLobe(size_t o) {
    std::vector<size_t> sample;
    const size_t stride = std::max<size_t>(1, (members_[o].size() + kLobeSample - 1) / kLobeSample);
    for (size_t j = 0; j < members_[o].size(); j += stride) sample.push_back(members_[o][j]);
    if (sample.size() < diffuse_options_.min_pixels) return;
    SpecularOptions coarse = options_.specular;
    coarse.emitter_samples = std::min(coarse.emitter_samples, kLobeGlossy);
    const SpecularView view = ComputeSpecularView(forward_, sample, coarse);
    const ObjectData k = std::move(Gather(forward_, view, out_.diffuse, objects_, frames_)[o]);
    const LobeEvidence lobe = FindLobe(view, k, out_.diffuse.Ke);
    LadderObject& lo = out_.ladder[o];
    lo.lobe_rd_shift = lobe.found ? lobe.rd_shift : 0.0;
    lo.lobe_alpha = lobe.found ? lobe.alpha : 0.0;
    // The same with the room's light through the lobe (LobeRadiance), on
    // fewer of the pixels: a glossy surface whose highlight does not show
    // still reflects the room, which its diffuse rd takes in.
    const ObjectData few = k.Every(std::max<size_t>(1, (k.L.size() + kRoomLobeSample - 1) / kRoomLobeSample));
    const std::vector<std::vector<Eigen::Vector3d>> room = LobeRadiance(
        forward_, view, out_.diffuse.final.radiosity.B,
        std::vector<double>(std::begin(kLobeAlphas), std::end(kLobeAlphas)), kRoomLobeRays, few.entries);
    const LobeEvidence with_room = FindLobe(view, few, out_.diffuse.Ke, &room);
    lo.room_lobe_rd_shift = with_room.found ? with_room.rd_shift : 0.0;
    lo.room_lobe_alpha = with_room.found ? with_room.alpha : 0.0;
  }

  // The room's light through a lobe (LobeRadiance) on the entries of `on`,
  // from `diffuse`'s radiosity solution.
  RoomLight RoomLightOn(const SpecularView& on, const DiffuseRecovery& diffuse) const {
    return [this, &on, &diffuse](double alpha, const ObjectData& d, const std::vector<size_t>& js) {
      std::vector<size_t> entries(js.size());
      for (size_t t = 0; t < js.size(); ++t) entries[t] = d.entries[js[t]];
      const auto E = LobeRadiance(forward_, on, diffuse.final.radiosity.B, {alpha}, kRoomLobeRays, entries);
      std::vector<Eigen::Vector3d> out(d.L.size(), Eigen::Vector3d::Zero());
      for (size_t t = 0; t < js.size(); ++t) out[js[t]] = E[0][t];
      return out;
    };
  }

  // Climbs the candidates not yet climbed (climbed_), seen in `on`, into
  // `into`; returns those it climbed.
  std::vector<size_t> ClimbInto(const SpecularView& on, const DiffuseRecovery& diffuse,
                                std::vector<LadderObject>* into) const {
    const std::vector<ObjectData> data = Gather(forward_, on, diffuse, objects_, frames_);
    const RoomLight room = RoomLightOn(on, diffuse);
    std::vector<size_t> climbing;
    for (size_t o = 0; o < objects_; ++o)
      if (candidate_[o] && !climbed_[o] && !data[o].L.empty()) climbing.push_back(o);
    // The objects climb side by side: each writes only its own LadderObject,
    // and its fits are serial (SolveWard), so the result does not depend on
    // the thread count.
    tbb::parallel_for(
        size_t(0), climbing.size(),
        [&](size_t c) {
          const size_t o = climbing[c];
          const size_t cap = options_.max_climb_pixels, count = data[o].L.size();
          const ObjectData sampled =
              cap > 0 && count > cap ? data[o].Every((count + cap - 1) / cap) : ObjectData();
          ClimbLadder(on, sampled.L.empty() ? data[o] : sampled, diffuse.Ke, diffuse.objects[o].rd, sigma_[o],
                      {options_.threshold_factor, out_.bias, curved_noise_[o]}, diffuse_options_.min_pixels,
                      frames_[o] ? &*frames_[o] : nullptr, no_frame_[o], &(*into)[o], &room);
        },
        tbb::simple_partitioner());
    return climbing;
  }

  // The climb on the rounds' view, timed (climb_s_).
  void Climb() {
    const auto start = Clock::now();
    for (size_t o : ClimbInto(view_, out_.diffuse, &out_.ladder)) climbed_[o] = true;
    climb_s_ = SecondsSince(start);
  }

  // A time limit: the ladder climbed at k = 2 on a sample of each
  // candidate's pixels (a quarter, at least the Ward fits' 1000, all of a
  // smaller object), so its Ward fits see as many pixels as the real
  // ones. Predicted at k: the pilot's view scaled by the pixels, both parts
  // by (k / 2)^2 (an upper bound: the mirror ray and the per-pixel work do
  // not grow with k); the ladder then costs the view, two climbs and a
  // diffuse recovery again (as the first one).
  void PlanGlossy() {
    const auto start = Clock::now();
    LadderPlan& plan = out_.plan;
    plan.available_s = Left();
    std::vector<size_t> sample;
    for (size_t o = 0; o < objects_; ++o) {
      if (!candidate_[o]) continue;
      const size_t n = members_[o].size(), keep = std::min(n, std::max<size_t>(n / 4, 1000));
      const size_t stride = std::max<size_t>(1, n / std::max<size_t>(keep, 1));
      for (size_t j = 0; j < n; j += stride) sample.push_back(members_[o][j]);
    }
    SpecularOptions pilot_options = options_.specular;
    pilot_options.emitter_samples = kPilotGlossy;
    const SpecularView pilot = ComputeSpecularView(forward_, sample, pilot_options);
    const double view_s =
        SecondsSince(start) * double(candidates_pixels_.size()) / double(std::max<size_t>(sample.size(), 1));
    const auto climb_start = Clock::now();
    std::vector<LadderObject> scratch = out_.ladder;
    ClimbInto(pilot, out_.diffuse, &scratch);
    const double pilot_climb_s = SecondsSince(climb_start);
    plan.pilot_s = SecondsSince(start);
    plan.fits = false;
    for (int k : kGlossyChoices) {
      if (k > options_.specular.emitter_samples) continue;
      const double scale = double(k * k) / (kPilotGlossy * kPilotGlossy);
      plan.glossy_samples = k;
      plan.predicted_s = scale * (view_s + 2 * pilot_climb_s) + diffuse_s_;
      if (plan.predicted_s <= Left()) {
        plan.fits = true;
        break;
      }
    }
    specular_.emitter_samples = plan.glossy_samples;
  }

  // What the confirmed specular objects fix for the next diffuse recovery:
  // their rd held, the surfaces their mirrors show observed there, the
  // lamp's light they throw (into `light`). False when none is held.
  bool Constraints(DiffuseConstraints* constraints, MirrorLight* light) const {
    constraints->held.assign(objects_, std::nullopt);
    bool any = false;
    for (size_t o = 0; o < objects_; ++o)
      if (candidate_[o] && out_.ladder[o].chosen > 0)
        constraints->held[o] = out_.ladder[o].rungs[out_.ladder[o].chosen].rd, any = true;
    if (!any) return false;
    constraints->mirror_view = &view_;
    std::vector<int> mirror_objects;
    for (size_t o = 0; o < objects_; ++o)
      // Glossy objects too, as mirrors of their rs: the lobe blurs the
      // lamp's image (by about alpha radians) but moves the same power.
      if (candidate_[o] && out_.ladder[o].confirmed && out_.ladder[o].chosen > 0 &&
          out_.ladder[o].rungs[out_.ladder[o].chosen].rs.maxCoeff() > 0) {
        mirror_objects.push_back(int(o));
        constraints->light_rs.push_back(out_.ladder[o].rungs[out_.ladder[o].chosen].rs);
      }
    for (size_t k = 0; k < view_.pixels.size(); ++k) {
      const int o = view_.object[k];
      if (o < 0 || !candidate_[o] || out_.ladder[o].chosen <= 0 || !out_.ladder[o].confirmed) continue;
      const Rung& r = out_.ladder[o].rungs[out_.ladder[o].chosen];
      if (!IsMirror(r, options_.min_mirror_rs)) continue;
      const int seen = view_.reflected.object[k];
      if (seen < 0 || constraints->held[seen] || forward_.tracer().Emits(seen)) continue;
      constraints->mirror_entries.push_back(k);
      constraints->mirror_rd.push_back(r.rd);
      constraints->mirror_rs.push_back(r.rs);
      constraints->mirror_error.push_back(BeyondNoise(r.error, out_.ladder[o].noise));
    }
    if (!mirror_objects.empty()) {
      *light = ComputeMirrorLight(forward_, mirror_objects);
      constraints->light = light;
    }
    return true;
  }

  // Round `round`: climb with the current diffuse solution; then recover the
  // diffuse objects again with the specular ones held (Constraints); climb
  // again with that solution. False: no further round (none joined the
  // climb, or the time limit leaves no room for it).
  bool Round(int round) {
    const bool added = Overturn();
    if (candidates_pixels_.empty() || (round > 1 && !added)) return false;
    if (options_.seconds > 0 && round == 1) PlanGlossy();
    const std::vector<size_t> joined = NotInView(view_, candidates_pixels_, pixels_);
    // A later round costs the view of the pixels that joined and a diffuse
    // recovery (as the first); its climbs are guarded on their own.
    const double round_s = view_rate_ * double(joined.size()) + diffuse_s_;
    if (options_.seconds > 0 && round > 1 && round_s > Left()) {
      const std::string times = "predicted " + std::to_string(round_s).substr(0, 4) + " s, " +
                                std::to_string(std::max(Left(), 0.0)).substr(0, 4) + " s left";
      const std::string why = "the time budget left no room for round " + std::to_string(round) +
                              ", where it joined the climb (" + times + ")";
      out_.plan.skipped.push_back("round " + std::to_string(round) + " (" + times + ")");
      for (size_t o = 0; o < objects_; ++o)
        if (candidate_[o] && out_.ladder[o].rungs.size() == 1) out_.ladder[o].cut = why;
      return false;
    }
    // The view of the pixels that joined (a previous round's are kept).
    const auto view_start = Clock::now();
    AppendSpecularView(&view_, ComputeSpecularView(forward_, joined, specular_));
    if (round == 1) view_rate_ = SecondsSince(view_start) / double(std::max<size_t>(joined.size(), 1));
    if (progress_ && !progress_(0.4 + 0.15 * round)) throw Cancelled();
    Climb();
    DiffuseConstraints constraints;
    MirrorLight light;
    if (!Constraints(&constraints, &light)) return true;
    // The last round's render and radiance are not needed for the next:
    // released first, not held beside the new ones (recover's peak memory).
    out_.diffuse.final = ForwardResult();
    out_.diffuse.radiance = Image();
    out_.diffuse =
        RecoverDiffuse(forward_, photo_, usable_, diffuse_options_, reference_, {}, &constraints, paper_);
    KeepHistory();
    climbed_.assign(objects_, false);
    out_.rounds = round + 1;
    // The held objects keep their first-round diffuse figures for the diffuse rung.
    for (size_t o = 0; o < objects_; ++o)
      if (out_.diffuse.objects[o].role == ObjectRole::kHeld) {
        const size_t through = out_.diffuse.objects[o].pixels_through_mirror;
        out_.diffuse.objects[o] = first_round_[o];
        out_.diffuse.objects[o].pixels_through_mirror = through;
      }
    // The climb again with the refined solution, unless a time limit is
    // predicted short of it (its last climb's seconds): then the fits of the
    // climb before stand, on the earlier solution.
    if (options_.seconds > 0 && climb_s_ > Left())
      out_.plan.skipped.push_back("the climb of round " + std::to_string(round) +
                                  " on the refined diffuse solution (" +
                                  std::to_string(climb_s_).substr(0, 4) + " s the last time, " +
                                  std::to_string(std::max(Left(), 0.0)).substr(0, 4) + " s were left)");
    else
      Climb();
    return true;
  }

  // Whether each object shows a highlight (some pixel's mirror direction
  // sees an emitter: materials.json's highlight_visible, for every object),
  // and where a confirmed diffuse object's highlight could not have shown,
  // over all its pixels: where the highlight would show may be saturated (or
  // at a contour), and then it could not be tested either.
  void NoteUntestable() {
    std::vector<uint8_t> sees(pixels_, 0);
    tbb::parallel_for(size_t(0), pixels_, [&](size_t i) {
      const int o = g_.object[i];
      if (o >= 0 && g_.front[i] && out_.diffuse.objects[o].role != ObjectRole::kEmitter)
        sees[i] = MirrorSeesEmitter(forward_, i);
    });
    std::vector<bool> seen_usable(objects_, false);
    for (size_t i = 0; i < pixels_; ++i)
      if (sees[i]) {
        out_.ladder[g_.object[i]].highlight_visible = true;
        if (usable_[i]) seen_usable[g_.object[i]] = true;
      }
    for (size_t o = 0; o < objects_; ++o) {
      LadderObject& lo = out_.ladder[o];
      if (candidate_[o] || out_.diffuse.objects[o].role != ObjectRole::kDiffuse || !lo.confirmed) continue;
      if (seen_usable[o])
        lo.untested =
            "diffuse explains its pixels within the threshold, including where it would show a highlight";
      else if (lo.highlight_visible)
        lo.untested =
            "the pixels where a highlight would show are not usable (saturated, or at a contour), so the "
            "glossy rungs could not be tested from this photo";
      else
        lo.untested =
            "no pixel's mirror direction sees an emitter: a highlight could not show from this view, so "
            "the glossy rungs could not be tested";
    }
  }

  // The objects left diffuse that a mirror explains almost as well
  // (LadderObject::mirror_error_ratio under kMirrorLookalike): a mirror
  // facing a plain surface, or a glossy one reflecting the room, whose rd
  // then holds what it reflects.
  void NoteLookalikes() {
    for (size_t o = 0; o < objects_; ++o) {
      LadderObject& lo = out_.ladder[o];
      if (lo.chosen == 0 && lo.lobe_rd_shift > diffuse_options_.max_paper_error)
        lo.lookalike = "the lamps' light through a Ward lobe (alpha " + Significant(lo.lobe_alpha, 2) +
                       ") explains its pixels better than diffuse: it may be glossy, and that lobe's rd is " +
                       Significant(lo.lobe_rd_shift, 2) +
                       " from diffuse's (both fitted on the same pixels), over " +
                       Significant(diffuse_options_.max_paper_error, 2);
      if (lo.chosen == 0 && lo.room_lobe_rd_shift > kRoomLobeShift && lo.room_lobe_alpha < kRoomLobeMaxAlpha)
        lo.lookalike =
            (lo.lookalike.empty() ? "" : lo.lookalike + "; ") +
            "the lamps' and the room's light through a Ward lobe (alpha " +
            Significant(lo.room_lobe_alpha, 2) +
            ") explains its pixels better than diffuse: it may be glossy and reflect the room, and "
            "then its rd is " +
            Significant(lo.room_lobe_rd_shift, 2) + " off (over " + Significant(kRoomLobeShift, 2) + ")";
      if (lo.chosen == 0 && lo.mirror_term_rd_shift > kMirrorTermShift)
        lo.lookalike =
            (lo.lookalike.empty() ? "" : lo.lookalike + "; ") +
            "a diffuse + mirror account explains its pixels better than diffuse, with rd " +
            Significant(lo.mirror_term_rd_shift, 2) +
            " from diffuse's (both fitted on the same pixels): its rd may hold the room's reflection (a "
            "glossy surface whose highlight does not show)";
      const double ratio = lo.mirror_error_ratio;
      if (lo.chosen != 0 || !(ratio >= 0) || ratio >= kMirrorLookalike) continue;
      lo.lookalike = (lo.lookalike.empty() ? "" : lo.lookalike + "; ") +
                     "a mirror explains its pixels almost as well as diffuse (its error beyond the noise " +
                     std::to_string(ratio).substr(0, 4) + " times the diffuse rung's, under " +
                     std::to_string(kMirrorLookalike).substr(0, 3) +
                     "): from this photo it may as well reflect what it faces, and its rd may hold reflected "
                     "light";
    }
  }

  // The synthetic image: the specular objects' rungs on all their pixels.
  void SyntheticImage() {
    out_.image = out_.diffuse.final.image;
    std::vector<size_t> all;
    for (size_t i = 0; i < pixels_; ++i) {
      const int o = g_.object[i];
      if (o >= 0 && candidate_[o] && out_.ladder[o].chosen > 0 && g_.front[i]) all.push_back(i);
    }
    if (all.empty()) return;
    // The rounds' view, and the pixels it lacks (not usable: contours, saturated).
    SpecularView full = std::move(view_);
    AppendSpecularView(&full, ComputeSpecularView(forward_, NotInView(full, all, pixels_), specular_));
    const std::vector<ObjectData> data = Gather(forward_, full, out_.diffuse, objects_, frames_);
    const RoomLight room = RoomLightOn(full, out_.diffuse);
    for (size_t o = 0; o < objects_; ++o) {
      const ObjectData& d = data[o];
      if (d.L.empty() || !candidate_[o] || out_.ladder[o].chosen <= 0) continue;
      const Rung& r = out_.ladder[o].rungs[out_.ladder[o].chosen];
      // A Ward rung's room light through its lobe (the anisotropic one's
      // through the isotropic lobe of its rung below, as it was fitted).
      std::vector<Eigen::Vector3d> G = d.G;
      if (r.kind == RungKind::kIsotropic || r.kind == RungKind::kAnisotropic) {
        const Rung* iso = out_.ladder[o].Tried(RungKind::kIsotropic);
        std::vector<size_t> every(d.L.size());
        for (size_t j = 0; j < every.size(); ++j) every[j] = j;
        G = room(iso ? iso->alpha : r.alpha, d, every);
      }
      for (size_t j = 0; j < d.L.size(); ++j) {
        const size_t k = d.entries[j], i = full.pixels[k];
        const Eigen::Vector3d L = Predict(r, full, k, d.S[j], d.R[j], G[j], out_.diffuse.Ke, d.texel[j]);
        for (int c = 0; c < 3; ++c) out_.image.pixels[3 * i + c] = float(L[c]);
      }
    }
  }

  // The inputs.
  const ForwardModel& forward_;
  const Image& photo_;
  const std::vector<uint8_t>& usable_;
  const DiffuseRecoveryOptions& diffuse_options_;
  const LadderOptions& options_;
  const PhotometricReference* reference_;
  const Progress& progress_;
  const PhotometricReference* paper_;
  const Scene& scene_;
  const PixelGeometry& g_;
  const size_t objects_, pixels_;
  const SteadyClock::time_point started_;

  // Per object (Thresholds): usable pixels, texture frame (or why none),
  // noise sigma (first and second differences), candidacy.
  std::vector<std::vector<size_t>> members_;
  std::vector<std::optional<TextureFrame>> frames_;
  std::vector<std::string> no_frame_;
  std::vector<double> sigma_, curved_noise_;
  std::vector<bool> candidate_;
  std::vector<size_t> candidates_pixels_;
  // Objects already climbed with the current diffuse solution: a new round's
  // first climb redoes only the objects that joined (the view of a pixel does
  // not depend on which other pixels it is computed with).
  std::vector<bool> climbed_;
  std::vector<ObjectFit> first_round_;  // the first diffuse recovery's objects

  SpecularOptions specular_;  // the view's (the plan's glossy samples)
  SpecularView view_;         // the candidates' pixels, as rounds add them
  double diffuse_s_ = 0;      // the first diffuse recovery's seconds
  double climb_s_ = 0;        // the last full climb's seconds
  double view_rate_ = 0;      // seconds a pixel of the view took (round 1)
  Recovery out_;
};

}  // namespace

Recovery RecoverMaterials(const ForwardModel& forward, const Image& photo, const std::vector<uint8_t>& usable,
                          const DiffuseRecoveryOptions& diffuse_options, const LadderOptions& options,
                          const PhotometricReference* reference, const Progress& progress,
                          const PhotometricReference* paper) {
  options.Check();
  return LadderRun(forward, photo, usable, diffuse_options, options, reference, progress, paper).Run();
}

}  // namespace lumiere
