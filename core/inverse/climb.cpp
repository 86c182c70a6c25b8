#include "core/inverse/climb.h"

#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

#include "core/base/format.h"
#include "core/inverse/ward_fit.h"
#include "core/io/material_model.h"

namespace lumiere {

// Implausible (climb.h): the rules, from docs/ladder.md "Plausible rungs":
// - a specular colour unlike grey's or any metal's: rs's smallest channel
//   under a quarter of its largest (gold's, the most coloured metal's, is
//   about 0.3 of it), or rs zero in every channel (the rung is diffuse with
//   parameters to spare);
// - a Ward lobe whose lamp light is nowhere a quarter of the diffuse light
//   (Rung::peak, the 99th percentile of rs D / rd S): a highlight that
//   does not show, whose fit only reweighs the direct light against the
//   indirect.
// Chosen on the randomised family's tuning half: the spurious lobes of its
// diffuse walls and floors peak under 0.15 but for three, its posters'
// lobes and mirror terms are coloured (rs 0 in one channel, 0.9 in another),
// the lobes fitted to its glossy objects' highlights peak at 0.22-3.6 with
// grey rs.
constexpr double kMinSpecularChroma = 0.25;
constexpr double kMinLobePeak = 0.25;
std::string Implausible(const Rung& r) {
  if (r.kind == RungKind::kDiffuse || r.kind == RungKind::kPerfectMirror || r.kind == RungKind::kTextured)
    return "";
  const double most = r.rs.maxCoeff(), least = r.rs.minCoeff();
  if (!(most > 0)) return "rs is zero in every channel (or the fit did not finish)";
  if (least < kMinSpecularChroma * most)
    return "its specular colour is unlike grey's or any metal's (rs " + Significant(r.rs[0], 2) + ", " +
           Significant(r.rs[1], 2) + ", " + Significant(r.rs[2], 2) + ")";
  if ((r.kind == RungKind::kIsotropic || r.kind == RungKind::kAnisotropic) && r.peak < kMinLobePeak)
    return "its lobe's lamp light is at most " + Significant(r.peak, 2) +
           " of the diffuse light (a highlight that does not show)";
  return "";
}

namespace {

// The rungs tried on one object so far, and the one confirmed.
class Climb {
 public:
  Climb(LadderObject* out, size_t n) : out_(out), n_(n) {
    out_->rungs.clear();
    out_->untested.clear();
    out_->confirmed = false;
    out_->chosen = -1;
  }
  // Adds a rung, scored by `s` (or by its fit, already; its BIC from
  // `bic_sad` where given); true when it is confirmed: under its threshold
  // (the object's, or a glossy rung's own) with a lower BIC than every rung
  // below it.
  bool Add(Rung r, const std::optional<Scores>& s, double bic_sad = -1) {
    if (s) r.error = s->error, r.bic = Bic(bic_sad >= 0 ? bic_sad : s->sad, n_, r.parameters);
    out_->rungs.push_back(std::move(r));
    const Rung& added = out_->rungs.back();
    if (out_->rungs.size() == 1) {
      lowest_bic_ = added.bic;
      return false;
    }
    const std::string implausible = Implausible(added);
    if (!implausible.empty()) {
      const RungName name = NameOf(added.kind);
      Untested(std::string(name.variant.empty() ? ModelName(name.model) : name.variant) +
               (name.variant.empty() ? "" : " mirror") + " set aside: " + implausible);
      return false;
    }
    if (added.error <= (added.threshold > 0 ? added.threshold : out_->threshold) && added.bic < lowest_bic_) {
      out_->chosen = int(out_->rungs.size()) - 1;
      out_->confirmed = true;
      lowest_bic_ = added.bic;
      // Diffuse + specular's mirror term and the Ward rungs' lobes are
      // rival accounts of the same light: a confirmed mirror term is weighed
      // against the lobes still to come by BIC, not taken first.
      return added.kind != RungKind::kDiffuseSpecular;
    }
    lowest_bic_ = std::min(lowest_bic_, added.bic);
    return false;
  }
  bool Confirmed() const { return out_->confirmed; }
  // Why a higher rung was not tried, after any earlier reason.
  void Untested(const std::string& why) { out_->untested += (out_->untested.empty() ? "" : "; ") + why; }
  // None explains the pixels within the threshold: the rung of lowest BIC,
  // but above diffuse only when it removes more error than the threshold
  // itself (more than bias and noise could account for).
  void KeepLowestBic() {
    const std::vector<Rung>& rungs = out_->rungs;
    int best = 0;
    for (size_t r = 1; r < rungs.size(); ++r)
      if (rungs[r].bic < rungs[best].bic && Implausible(rungs[r]).empty()) best = int(r);
    out_->chosen = best > 0 && rungs[0].error - rungs[best].error > out_->threshold ? best : 0;
    // Diffuse within the threshold on all its pixels, climbed because a
    // mirror explained a sample better (`overturned`), and no plausible
    // rung confirmed: diffuse, confirmed.
    out_->confirmed = out_->chosen == 0 && !out_->overturned.empty() && rungs[0].error <= out_->threshold;
  }
  const std::vector<Rung>& rungs() const { return out_->rungs; }

 private:
  LadderObject* out_;
  size_t n_;  // pixel channels scored
  double lowest_bic_ = 0;
};

// The rungs whose parameters are linear in the predictors (diffuse S, mirror
// R), added to the climb in ladder order up to the first confirmed one; true
// when one is and ends the climb (a confirmed diffuse + mirror does not: the
// Ward rungs are weighed against it).
bool LinearRungs(const ObjectData& d, const Eigen::Vector3d& rd_diffuse, Climb* climb) {
  Rung diffuse;
  diffuse.kind = RungKind::kDiffuse, diffuse.parameters = 3, diffuse.rd = rd_diffuse;
  // Its error is the recovery's rd's (what it reports, against the
  // threshold); its BIC, against which the higher rungs are weighed, is that
  // of rd refitted as they are fitted (the same pixels, the same L1 fit):
  // the recovery's rd is fitted by least squares on all the object's pixels
  // with the room's light, and a higher rung that only refits rd on the
  // climb's pixels (diffuse + specular with rs at 0 on a wall) would win by
  // the difference of the fits, not by what it adds.
  const Eigen::Vector3d rd_refit = FitDiffuse(d);
  const Scores refit = Score(d, [&](size_t j) { return Eigen::Vector3d(rd_refit.cwiseProduct(d.S[j])); });
  climb->Add(diffuse, Score(d, [&](size_t j) { return Eigen::Vector3d(rd_diffuse.cwiseProduct(d.S[j])); }),
             refit.sad);

  Rung perfect;
  perfect.kind = RungKind::kPerfectMirror, perfect.rs = Eigen::Vector3d::Ones();
  if (climb->Add(perfect, Score(d, [&](size_t j) { return d.R[j]; }))) return true;

  Rung imperfect;
  imperfect.kind = RungKind::kImperfectMirror, imperfect.parameters = 3;
  imperfect.rs = FitMirror(d);
  if (climb->Add(imperfect,
                 Score(d, [&](size_t j) { return Eigen::Vector3d(imperfect.rs.cwiseProduct(d.R[j])); })))
    return true;

  Scores scores;
  Rung both = DiffuseMirrorRung(d, &scores);
  return climb->Add(std::move(both), scores);
}

// Textured: rd per texel, fitted on all the object's pixels (`all`), scored
// on `d` as the rungs below it.
Rung TexturedRung(const TextureFrame& frame, const ObjectData& all, const ObjectData& d, Scores* scores) {
  Rung textured;
  textured.kind = RungKind::kTextured;
  textured.texture = std::make_shared<const TextureMap>(FitTexture(frame, all.texel, all.L, all.S));
  textured.parameters = 3 * textured.texture->seen;
  textured.rd = textured.texture->mean;
  const TextureMap& map = *textured.texture;
  *scores =
      Score(d, [&](size_t j) { return Eigen::Vector3d(TexelRd(map, d.texel[j]).cwiseProduct(d.S[j])); });
  return textured;
}

}  // namespace

Rung DiffuseMirrorRung(const ObjectData& d, Scores* scores) {
  Rung both;
  both.kind = RungKind::kDiffuseSpecular, both.parameters = 6;
  std::tie(both.rd, both.rs) = FitTwo(
      d, [&](size_t j) { return d.S[j]; }, [&](size_t j) { return d.R[j]; });
  both.peak = Peak(d, both.rd, both.rs, d.R);  // reported; no floor on it (docs/ladder.md)
  *scores = Score(d, [&](size_t j) {
    return Eigen::Vector3d(both.rd.cwiseProduct(d.S[j]) + both.rs.cwiseProduct(d.R[j]));
  });
  return both;
}

LobeEvidence FindLobe(const SpecularView& view, const ObjectData& d, const std::vector<Eigen::Vector3d>& Ke,
                      const std::vector<std::vector<Eigen::Vector3d>>* room) {
  LobeEvidence best;
  const size_t n = 3 * d.L.size();
  if (d.L.empty()) return best;
  const Eigen::Vector3d rd0 = FitDiffuse(d);
  const double diffuse_bic =
      Bic(Score(d, [&](size_t j) { return Eigen::Vector3d(rd0.cwiseProduct(d.S[j])); }).sad, n, 3);
  std::vector<Eigen::Vector3d> D(d.L.size());
  for (size_t a = 0; a < std::size(kLobeAlphas); ++a) {
    const double alpha = kLobeAlphas[a];
    for (size_t j = 0; j < d.L.size(); ++j) {
      D[j] = GlossyDirect(view, d.entries[j], Ke, alpha, alpha, view.normal[d.entries[j]].unitOrthogonal());
      if (room) D[j] += (*room)[a][j];
    }
    Rung lobe;
    lobe.kind = RungKind::kIsotropic, lobe.parameters = 7, lobe.alpha = alpha;
    std::tie(lobe.rd, lobe.rs) = FitTwo(
        d, [&](size_t j) { return d.S[j]; }, [&](size_t j) { return D[j]; });
    lobe.peak = Peak(d, lobe.rd, lobe.rs, D);
    const Scores scores = Score(d, [&](size_t j) {
      return Eigen::Vector3d(lobe.rd.cwiseProduct(d.S[j]) + lobe.rs.cwiseProduct(D[j]));
    });
    const double gain = diffuse_bic - Bic(scores.sad, n, lobe.parameters);
    if (gain > best.bic_gain && Implausible(lobe).empty())
      best = {true, alpha, gain, (lobe.rd - rd0).cwiseAbs().maxCoeff(), lobe.rs};
  }
  return best;
}

// Climbs the ladder for one object from its diffuse rung (rd given), rung by
// rung, stopping at the first confirmed one (a confirmed diffuse + mirror
// rung is weighed against the Ward rungs first; implausible rungs are set
// aside: docs/ladder.md, "Choosing a rung"). Every rung is fitted and scored
// on the pixels whose mirror direction sees something known (ObjectData::
// known) when there are at least `min_known` of them, else on all.
void ClimbLadder(const SpecularView& view, const ObjectData& all, const std::vector<Eigen::Vector3d>& Ke,
                 const Eigen::Vector3d& rd_diffuse, double sigma, const ThresholdTerms& terms,
                 size_t min_known, const TextureFrame* frame, const std::string& no_frame, LadderObject* out,
                 const RoomLight* room) {
  const ObjectData known = all.Known();
  const ObjectData& d = known.L.size() >= min_known ? known : all;
  out->known_fraction = all.L.empty() ? 0.0 : double(known.L.size()) / double(all.L.size());
  // An earlier climb's Ward rungs (a re-climb with a refined diffuse
  // solution): starts for the fits.
  std::optional<Rung> seed_isotropic, seed_anisotropic;
  if (const Rung* r = out->Tried(RungKind::kIsotropic)) seed_isotropic = *r;
  if (const Rung* r = out->Tried(RungKind::kAnisotropic)) seed_anisotropic = *r;
  Climb climb(out, 3 * d.L.size());
  if (LinearRungs(d, rd_diffuse, &climb)) return;

  ObjectData with_room;  // d with the room's light through the isotropic lobe
  const Rung ward = FitIsotropic(view, d, Ke, sigma, terms, seed_isotropic ? &*seed_isotropic : nullptr, room,
                                 &with_room);  // scored by the fit itself
  if (climb.Add(ward, std::nullopt)) return;
  // A lobe to shape: the anisotropic search only where the isotropic lobe
  // explains at least a tenth of the diffuse rung's error (a poster or a
  // misregistered object gains nothing from it, and the search is the
  // ladder's costliest step).
  const double diffuse_error = climb.rungs()[0].error;
  if (ward.error < 0.9 * diffuse_error) {
    // The room's light through the isotropic lobe stands for the anisotropic one's.
    if (climb.Add(FitAnisotropic(view, room ? with_room : d, Ke, sigma, ward, terms,
                                 seed_anisotropic ? &*seed_anisotropic : nullptr),
                  std::nullopt))
      return;
  } else {
    climb.Untested(
        "the isotropic lobe explains almost nothing of the diffuse rung's error, so the anisotropic rung "
        "was not tried");
  }
  if (climb.Confirmed()) return;  // diffuse + specular, which no lobe beat
  // Not textured where a plausible specular rung explains at least a tenth
  // of the diffuse rung's error (the anisotropic rule's tenth, the other
  // way): a texture would bake the reflection in.
  double specular_best = diffuse_error;
  for (const Rung& r : climb.rungs())
    if (Implausible(r).empty()) specular_best = std::min(specular_best, r.error);
  if (specular_best < 0.9 * diffuse_error) {
    climb.Untested(
        "a specular rung explains more than a tenth of the diffuse rung's error, so the textured rung, "
        "which would take the reflection for a texture, was not tried");
  } else if (frame) {
    Scores scores;
    Rung textured = TexturedRung(*frame, all, d, &scores);
    if (climb.Add(std::move(textured), scores)) return;
  } else {
    climb.Untested("the textured rung was not tried: " + no_frame);
  }
  climb.KeepLowestBic();
}

}  // namespace lumiere
