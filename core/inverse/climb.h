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
                 size_t min_known, const TextureFrame* frame, const std::string& no_frame, LadderObject* out);

}  // namespace lumiere
