// One object's climb of the ladder (core/inverse/ladder.h): its rungs fitted
// and scored in ladder order on the photo and predictors of its pixels
// (ObjectData, core/inverse/rung_fit.h), up to the first confirmed one (but
// a confirmed diffuse + mirror rung, which the Ward rungs may still beat).
#pragma once

#include <string>
#include <vector>

#include "core/inverse/ladder.h"
#include "core/inverse/rung_fit.h"
#include "core/inverse/specular.h"
#include "core/inverse/texture.h"

namespace lumiere {

// Climbs the ladder for one object from its diffuse rung (rd given), rung by
// rung, stopping at the first confirmed one (a confirmed diffuse + mirror
// rung is weighed against the Ward rungs first; implausible rungs are set
// aside: docs/ladder.md, "Choosing a rung"). Every rung is fitted and scored
// on the pixels whose mirror direction sees something known (ObjectData::
// known) when there are at least `min_known` of them, else on all.
void ClimbLadder(const SpecularView& view, const ObjectData& all, const std::vector<Eigen::Vector3d>& Ke,
                 const Eigen::Vector3d& rd_diffuse, double sigma, const ThresholdTerms& terms,
                 size_t min_known, const TextureFrame* frame, const std::string& no_frame, LadderObject* out,
                 const RoomLight* room = nullptr);

// Why a rung cannot be the answer whatever its fit (docs/ladder.md,
// "Plausible rungs": a specular colour unlike grey's or any metal's, rs zero,
// a Ward lobe whose lamp light is nowhere a quarter of the diffuse light),
// or empty.
std::string Implausible(const Rung& r);

// The diffuse + mirror rung fitted to d's pixels (rd S + rs R, FitTwo), its
// peak set, and its scores (the climb's rung 4, and the mirror check's
// diffuse + mirror account).
Rung DiffuseMirrorRung(const ObjectData& d, Scores* scores);

// Whether the lamps' light through a Ward lobe explains an object's pixels
// better than diffuse alone (docs/ladder.md, "Choosing a rung": a lamp's
// highlight off the mirror ray): L = rd S + rs D(alpha), fitted at each
// alpha of kLobeAlphas. Without `room`, the room's light through the lobe is
// left out (on a flat surface it trades with rd wherever no highlight
// shows); with it, L = rd S + rs (D(alpha) + E(alpha)), E the room's light
// through the lobe (LobeRadiance). Of the plausible lobes (Implausible: rs
// grey or a metal's colour, its light at least a quarter of the diffuse
// light somewhere), the one of lowest BIC (7 parameters against diffuse's
// 3, refitted on the same pixels), where it beats diffuse. `view` must hold
// the glossy samples of d's entries.
struct LobeEvidence {
  bool found = false;
  double alpha = 0;
  double bic_gain = 0;  // diffuse's BIC minus the lobe's
  double rd_shift = 0;  // the largest |rd - refitted diffuse's rd| over the channels
  Eigen::Vector3d rs = Eigen::Vector3d::Zero();
};
// The roughnesses the lobe check tries, over the family's range (0.01-0.4),
// a factor of about 2 apart.
inline constexpr double kLobeAlphas[] = {0.02, 0.05, 0.1, 0.2, 0.4};
// `room`: per alpha of kLobeAlphas, per entry of d, E (LobeRadiance).
LobeEvidence FindLobe(const SpecularView& view, const ObjectData& d, const std::vector<Eigen::Vector3d>& Ke,
                      const std::vector<std::vector<Eigen::Vector3d>>* room = nullptr);

}  // namespace lumiere
