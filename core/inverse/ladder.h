// The hypothesis ladder (docs/method.md): every object starts diffuse and
// moves up only while the error between photo and synthetic image on its
// pixels stays above its threshold:
//   diffuse -> perfect mirror -> imperfect mirror -> diffuse + specular
//   -> isotropic Ward -> anisotropic Ward -> textured (core/inverse/texture.h; for
//   objects that can be unwarped, rd per texel, 3 parameters a texel).
//
// Threshold of object o (docs/ladder.md, "The ladder"):
//   T_o = factor x max(noise_o, bias),
// noise_o the relative L1 error that the image noise alone gives on o's
// pixels (sigma from the differences of neighbouring pixels, a robust
// estimate independent of any model), bias the relative L1 error of the
// forward model where the answer is known (the tags' paper of known albedo),
// or `default_bias` without a paper reference.
// The glossy rungs (isotropic, anisotropic Ward) have their own (Rung::
// threshold): the bias weighted by the share of their prediction that comes
// from the radiosity solution (the lamp through the lobe is computed directly,
// within 1%), and the noise from second differences (a highlight's slope is
// not noise).
//
// A rung is confirmed when its error is under T_o and its Bayesian
// information criterion (n ln(RSS / n) + k ln n, n pixel channels, k
// parameters) beats every lower rung's: the improvement must be larger than
// its extra parameters would buy on noise alone. When no rung gets under
// T_o, the rung of lowest BIC is kept and the object is flagged unreliable.
// Exceptions to "stop at the first rung under the threshold" (docs/ladder.md,
// "Choosing a rung"): a mirror with no more parameters than diffuse
// (perfect: none; imperfect: rs) that fits better is never passed over for
// diffuse (those objects climb too); a confirmed diffuse + mirror rung is still
// weighed against the Ward rungs; diffuse's BIC is that of rd refitted as
// the higher rungs are fitted. A rung whose specular part is implausible (a
// colour unlike grey's or a metal's, or a term nowhere a quarter of the
// diffuse light) is set aside.
//
// Rounds: a diffuse recovery of everything; the ladder for the objects above
// their threshold; then a diffuse recovery again with the confirmed specular
// objects held (their rd in the radiosity, their rs in the image) and the
// surfaces seen in confirmed mirrors observed there; then the specular
// objects refitted with that solution.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/inverse/inverse.h"
#include "core/inverse/specular.h"
#include "core/inverse/texture.h"
#include "core/io/material_model.h"

namespace lumiere {

struct LadderOptions {
  double threshold_factor = 4.7;  // T = factor x max(noise, bias); docs/ladder.md says how it was chosen
  double default_bias = 0.03;     // relative L1 error of the forward model when no paper measures it
  double min_mirror_rs = 0.2;     // a mirror observes what it reflects only where rs >= this in every channel
  // The most pixels of an object its rungs are fitted and scored on (every
  // n-th of them); 0: all. `recover --budget` sets it (core/render/budget.h).
  size_t max_climb_pixels = 0;
  // The seconds RecoverMaterials may take from its start (`recover
  // --budget`); 0: no limit. With a limit, a pilot of the ladder chooses the
  // glossy samples (at most specular.emitter_samples) that fit what the
  // first diffuse recovery leaves, and later climbs and rounds that would not
  // fit are skipped, each named in Recovery::plan, as the lobe checks left
  // when no time is (docs/budget.md).
  double seconds = 0;
  SpecularOptions specular;
  void Check() const;
};

// The ladder's rungs, in ladder order.
enum class RungKind {
  kDiffuse,          // rd (3 parameters)
  kPerfectMirror,    // rs = 1 (none)
  kImperfectMirror,  // rs (3)
  kDiffuseSpecular,  // rd and a mirror term rs (6)
  kIsotropic,        // rd, rs and a Ward lobe alpha (7)
  kAnisotropic,      // rd, rs, alpha_x, alpha_y and the direction (9)
  kTextured,         // rd per texel (3 a seen texel)
};

// A rung's names in materials.json: its model, and the mirrors' variant
// ("perfect", "imperfect"; empty for the other rungs).
struct RungName {
  MaterialModel model;
  std::string_view variant;
};
RungName NameOf(RungKind kind);

struct Rung {
  RungKind kind = RungKind::kDiffuse;
  double error = 0;  // the spec's relative L1 error
  // The glossy rungs' own threshold (docs/ladder.md, "Thresholds"); 0: the object's.
  double threshold = 0;
  double bic = 0;
  // The specular rungs with a diffuse part (diffuse + specular, the Ward
  // rungs): how bright their specular term is against the diffuse light
  // where it is brightest, the 99th percentile over the object's pixels of
  // rs X / rd S (X: the mirror term R, or the lobe's lamp light D; channels
  // summed). Under a quarter, a Ward rung is set aside (climb.cpp); diffuse +
  // specular's is only reported.
  double peak = 0;
  int parameters = 0;
  // The rung's parameters: those its kind uses (RungKind's comments), the
  // others zero.
  Eigen::Vector3d rd = Eigen::Vector3d::Zero(), rs = Eigen::Vector3d::Zero();
  double alpha = 0;    // isotropic; for anisotropic, alpha_x (along direction)
  double alpha_y = 0;  // anisotropic
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // anisotropic: world unit x
  std::shared_ptr<const TextureMap> texture;            // textured (rd: the seen texels' mean)
  // The Ward rungs' standard errors (from the fit's covariance).
  Eigen::Vector3d rs_stderr = Eigen::Vector3d::Zero();
  double alpha_stderr = 0;                              // isotropic alpha; anisotropic alpha_x
  double alpha_y_stderr = 0, direction_stderr_deg = 0;  // anisotropic
  // Anisotropic: the best error at each angle of the direction about the
  // normal (degrees, -90..90 from the object's first tangent), the method's
  // error-vs-angle curve.
  std::vector<std::pair<double, double>> angle_curve;

  MaterialModel model() const { return NameOf(kind).model; }
};

struct LadderObject {
  std::vector<Rung> rungs;  // every rung tried, in ladder order
  int chosen = -1;          // index into rungs, -1: not on the ladder (emitter, unobserved)
  double threshold = 0, noise = 0;
  bool confirmed = false;  // the chosen rung is under the threshold
  std::string untested;    // why the higher rungs were not tested, when they were not
  std::string overturned;  // why a diffuse confirmation was set aside (a mirror explains it better)
  std::string cut;         // why a time limit (LadderOptions::seconds) left its climb out
  bool highlight_visible =
      false;                  // some pixel's mirror direction sees an emitter (any object but an emitter)
  double known_fraction = 0;  // of its pixels, those whose mirror direction sees something known
  // The mirror check's (Overturn, on a sample of its pixels: those that see
  // something known, or all where too few do): the imperfect mirror's error
  // over the refitted diffuse rung's, each beyond the noise's (1 where both
  // are within it; -1 where it was not checked). Left diffuse with this
  // under kMirrorLookalike, the object is unreliable (`lookalike` says why):
  // the photo does not tell the two apart.
  double mirror_error_ratio = -1;
  // The lobe check's (CheckLobe, after the rounds, on an object left diffuse
  // and confirmed): how far the rd of the plausible Ward lobe that explains
  // its pixels better than diffuse is from diffuse's refitted on the same
  // pixels, and that lobe's alpha (0, 0: none does; -1: not checked). Over
  // the rd goal (DiffuseRecoveryOptions::max_paper_error), the object is
  // unreliable (`lookalike`).
  double lobe_rd_shift = -1, lobe_alpha = 0;
  // The same with the room's light through the lobe (LobeRadiance) added to
  // the lamps'. Over kRoomLobeShift (0.06) at an alpha under 0.3, the object
  // is unreliable (`lookalike`) and climbs after the rounds; a Ward rung or a
  // mirror that climb ends on is taken, unreliable too.
  double room_lobe_rd_shift = -1, room_lobe_alpha = 0;
  // The mirror check's diffuse + mirror fit (on its sample; the last check's):
  // how far it puts rd from diffuse's refitted on the same pixels where its
  // rs is plausible and it beats diffuse by BIC (0: it does not; -1: not
  // checked). Left diffuse with this over kMirrorTermShift (0.12), the
  // object is unreliable (`lookalike`).
  double mirror_term_rd_shift = -1;
  std::string lookalike;

  const Rung* Chosen() const { return chosen >= 0 ? &rungs[chosen] : nullptr; }
  // The rung of that kind tried; nullptr if none was.
  const Rung* Tried(RungKind kind) const;
};

// What a time limit (LadderOptions::seconds) made of the ladder.
struct LadderPlan {
  int glossy_samples = 0;            // k chosen (k^2 per emitter triangle); 0: no limit was set
  double pilot_s = 0;                // the pilot's seconds
  double predicted_s = 0;            // the ladder's predicted seconds at that k
  double available_s = 0;            // what the first diffuse recovery left
  bool fits = true;                  // false: even the fewest samples were predicted over
  std::vector<std::string> skipped;  // the climbs, rounds and lobe checks left out for time, and why
};

struct Recovery {
  DiffuseRecovery diffuse;           // the last diffuse round (rd, Ke, scale, final radiosity)
  std::vector<LadderObject> ladder;  // per object
  Image image;                       // the synthetic image with the specular terms
  double bias = 0;                   // the forward model's measured relative error (or the default)
  std::string bias_source;
  int rounds = 1;
  // Every diffuse pass of every round, in order: the error over all observed
  // pixels and each object's (as DiffuseRecovery's), and where each round's
  // passes begin.
  std::vector<double> error_per_iteration;
  std::vector<std::vector<double>> object_error_per_iteration;
  std::vector<int> round_start;
  LadderPlan plan;
};

Recovery RecoverMaterials(const ForwardModel& forward, const Image& photo, const std::vector<uint8_t>& usable,
                          const DiffuseRecoveryOptions& diffuse_options, const LadderOptions& options,
                          const PhotometricReference* reference = nullptr, const Progress& progress = {},
                          const PhotometricReference* paper = nullptr);
// `reference` fixes the photometric scale (as RecoverDiffuse); `paper`, the
// tags' paper, measures the forward model's bias (it may be the same).

}  // namespace lumiere
