// The ladder's fits of one object (core/inverse/ladder.h): the photo and
// predictors on its pixels, the scores and criteria every rung is judged by,
// and the two-term fit the linear rungs share. RecoverMaterials gathers the
// data; ClimbLadder (core/inverse/climb.h) fits the rungs.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include "core/base/relative_error.h"
#include "core/inverse/ladder.h"
#include "core/inverse/specular.h"
#include "core/inverse/texture.h"

namespace lumiere {

// Per entry of one object: the photo L and the predictors of its rungs.
struct ObjectData {
  std::vector<size_t> entries;  // into the SpecularView
  // The photo, S = H / pi, the mirror direction's radiance and G, the room's
  // light besides the lamps' (the indirect irradiance / pi as gathered; the
  // Ward fits replace it by the room through their lobe, RoomLight).
  std::vector<Eigen::Vector3d> L, S, R, G;
  // R is known: the mirror direction sees an emitter, a tag's paper, nothing,
  // or a surface observed directly. (What it sees of a surface observed only
  // through this mirror is rs x that surface's rd: the two cannot be told
  // apart there.)
  std::vector<uint8_t> known;
  std::vector<int> texel;  // its texel in the object's TextureFrame, -1 none
  // Appends entry j of `d`.
  void Push(const ObjectData& d, size_t j) {
    entries.push_back(d.entries[j]), L.push_back(d.L[j]), S.push_back(d.S[j]), R.push_back(d.R[j]);
    G.push_back(d.G[j]), known.push_back(d.known[j]), texel.push_back(d.texel[j]);
  }
  ObjectData Known() const {
    ObjectData k;
    for (size_t j = 0; j < L.size(); ++j)
      if (known[j]) k.Push(*this, j);
    return k;
  }
  // The same, in place (no second copy held).
  void KeepKnown() {
    size_t n = 0;
    for (size_t j = 0; j < L.size(); ++j)
      if (known[j]) {
        entries[n] = entries[j], L[n] = L[j], S[n] = S[j], R[n] = R[j], G[n] = G[j], texel[n] = texel[j];
        known[n++] = 1;
      }
    for (auto* v : {&L, &S, &R, &G}) v->resize(n);
    entries.resize(n), known.resize(n), texel.resize(n);
  }
  // Every `stride`-th entry.
  ObjectData Every(size_t stride) const {
    ObjectData e;
    for (size_t j = 0; j < L.size(); j += stride) e.Push(*this, j);
    return e;
  }
};

// The relative L1 error that image noise alone gives on an object's pixels:
// sigma per channel from the differences of horizontally neighbouring usable
// pixels of the object (1.4826 median |d| / sqrt 2, robust to its edges and
// shading gradients), E|n| = sigma sqrt(2 / pi), over the mean radiance.
//
// `curved_out`: the same from second differences L(i-1) - 2 L(i) + L(i+1)
// (variance 6 sigma^2), which cancel the shading's local slope: a highlight's
// steep gradient passes for noise in first differences (room_ladder's brushed
// plate: 0.0246 from them, 0.0017 from second differences; on its diffuse
// objects the two agree within 5-19%). The glossy rungs' thresholds use it
// (GlossyThreshold).
double NoiseError(const Image& radiance, const std::vector<size_t>& members,
                  const std::vector<int>& member_of, int object, int width, double* sigma_out,
                  double* curved_out = nullptr);

// The room's light through an isotropic Ward lobe of roughness alpha at the
// entries js of d (LobeRadiance), in a vector of d's size (zero elsewhere):
// what the Ward rungs add to the lamps' light through their lobe.
using RoomLight = std::function<std::vector<Eigen::Vector3d>(double alpha, const ObjectData& d,
                                                             const std::vector<size_t>& js)>;

// The photo and predictors for the view's entries of each object (from the
// diffuse solution: S, R by ReflectedRadiance, G the indirect irradiance /
// pi; each entry's texel in its object's frame).
std::vector<ObjectData> Gather(const ForwardModel& forward, const SpecularView& view,
                               const DiffuseRecovery& diffuse, size_t objects,
                               const std::vector<std::optional<TextureFrame>>& frames);

// A rung's prediction at entry k of `view` (its S, R, G and texel given).
Eigen::Vector3d Predict(const Rung& r, const SpecularView& view, size_t k, const Eigen::Vector3d& S,
                        const Eigen::Vector3d& R, const Eigen::Vector3d& G,
                        const std::vector<Eigen::Vector3d>& Ke, int texel);

struct Scores {
  double error = 0, sad = 0;  // the spec's relative L1 error; the sum of absolute residuals
};

// The relative error of the lamp's light through a Ward lobe as the glossy
// rungs compute it (6 x 6 points per emitter triangle by default): within 1%
// of a 200 x 200 midpoint integral over the lamp for alpha 0.05 to 0.3
// (specular_test.cpp, GlossyDirectIntegratesTheLobeOverTheLamp).
constexpr double kLobeBias = 0.01;

// What a rung's threshold is made of (docs/ladder.md, "Thresholds").
struct ThresholdTerms {
  double factor = 0;        // LadderOptions::threshold_factor
  double bias = 0;          // the forward model's, measured on the tags' paper (or the default)
  double curved_noise = 0;  // the object's noise from second differences (NoiseError)
};

// A glossy rung's own threshold: factor x max(noise, bias of its prediction).
// Its prediction rd S + rs (D + G) has two parts: rd S + rs G comes from the
// radiosity solution, whose error the paper measures (bias); rs D, the lamp
// through the lobe, is computed directly from the lamp (kLobeBias). So its
// bias is theirs weighted by each part's share of the photo's radiance. The
// noise: second differences, as a highlight's slope is not noise.
// D: the lobe's light from the lamp at each of d's pixels, for the rung's lobe.
double GlossyThreshold(const ObjectData& d, const ThresholdTerms& terms, const Rung& r,
                       const std::vector<Eigen::Vector3d>& D);

// The 99th percentile over d's entries of rs X / rd S (channels summed):
// how bright a specular term X is against the diffuse light where it is
// brightest (Rung::peak).
double Peak(const ObjectData& d, const Eigen::Vector3d& rd, const Eigen::Vector3d& rs,
            const std::vector<Eigen::Vector3d>& X);

template <typename Predict>
Scores Score(const ObjectData& d, Predict predict) {
  RelativeL1 e;
  for (size_t j = 0; j < d.L.size(); ++j) e.Add(d.L[j], Eigen::Vector3d(predict(j)));
  Scores s;
  s.sad = e.difference;
  s.error = e.Value();
  return s;
}

// BIC with Laplace-distributed residuals (the spec's error is L1, and the
// residuals of a good rung have a few large ones at edges and highlights,
// which a Gaussian criterion would let decide): -2 ln L = 2 n ln(2 b) + 2 n
// with b = SAD / n, so up to a constant 2 n ln(SAD / n) + k ln n.
double Bic(double sad, size_t n, int k);

// min sum (L - a X - b Y)^2 over a, b >= 0, a + b <= 1 (one channel): the
// interior least-squares solution when feasible, else the best on the
// boundary (a = 0, b = 0, a + b = 1).
std::pair<double, double> TwoTermFit(double xx, double xy, double yy, double lx, double ly, double ll);

// Per channel fit of L = a X + b Y minimising the sum of absolute residuals
// (the spec's error), by iteratively reweighted least squares (weights
// 1 / max(|r|, 1e-3 mean L), six passes from the least-squares start).
template <typename X, typename Y>
std::pair<Eigen::Vector3d, Eigen::Vector3d> FitTwo(const ObjectData& d, X x, Y y,
                                                   const std::vector<size_t>* subset = nullptr) {
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), b = Eigen::Vector3d::Zero();
  const size_t n = subset ? subset->size() : d.L.size();
  for (int c = 0; c < 3; ++c) {
    double mean = 0;
    for (size_t t = 0; t < n; ++t) mean += d.L[subset ? (*subset)[t] : t][c] / double(std::max<size_t>(n, 1));
    const double floor = std::max(1e-3 * mean, 1e-12);
    for (int pass = 0; pass < 7; ++pass) {
      double xx = 0, xy = 0, yy = 0, lx = 0, ly = 0, ll = 0;
      for (size_t t = 0; t < n; ++t) {
        const size_t j = subset ? (*subset)[t] : t;
        const double X_ = x(j)[c], Y_ = y(j)[c], L = d.L[j][c];
        const double w = pass == 0 ? 1.0 : 1.0 / std::max(std::abs(L - a[c] * X_ - b[c] * Y_), floor);
        xx += w * X_ * X_, xy += w * X_ * Y_, yy += w * Y_ * Y_, lx += w * L * X_, ly += w * L * Y_,
            ll += w * L * L;
      }
      std::tie(a[c], b[c]) = TwoTermFit(xx, xy, yy, lx, ly, ll);
    }
  }
  return {a, b};
}

// rd alone fitted to d's pixels by FitTwo (L = rd S): diffuse refitted as
// the higher rungs are fitted, for comparing them fairly.
inline Eigen::Vector3d FitDiffuse(const ObjectData& d) {
  return FitTwo(
             d, [&](size_t j) { return d.S[j]; }, [](size_t) { return Eigen::Vector3d::Zero().eval(); })
      .first;
}

// rs alone fitted to d's pixels by FitTwo (L = rs R): the imperfect mirror.
inline Eigen::Vector3d FitMirror(const ObjectData& d) {
  return FitTwo(
             d, [](size_t) { return Eigen::Vector3d::Zero().eval(); }, [&](size_t j) { return d.R[j]; })
      .second;
}

// A texel's rd; the map's mean where the texel is unknown or unseen.
Eigen::Vector3d TexelRd(const TextureMap& map, int texel);

}  // namespace lumiere
