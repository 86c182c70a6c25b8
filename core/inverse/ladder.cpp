#include "core/inverse/ladder.h"

#include <ceres/ceres.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

#include "core/base/error.h"
#include "core/base/seconds.h"
#include "core/inverse/texture.h"
#include "core/inverse/ward.h"

namespace lumiere {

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

using Clock = SteadyClock;

// The glossy sample counts a time limit chooses from (k, k^2 per emitter
// triangle), most first; the pilot climbs at the last but one (k = 2).
constexpr int kGlossyChoices[] = {6, 5, 4, 3, 2, 1};
constexpr int kPilotGlossy = 2;

Eigen::Vector3d PixelOf(const Image& image, size_t i) {
  return {image.pixels[3 * i], image.pixels[3 * i + 1], image.pixels[3 * i + 2]};
}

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
                  double* curved_out = nullptr) {
  std::vector<double> d[3], d2[3];
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i : members) {
    mean += PixelOf(radiance, i);
    if ((i + 1) % width == 0 || member_of[i + 1] != object) continue;
    for (int c = 0; c < 3; ++c)
      d[c].push_back(std::abs(radiance.pixels[3 * (i + 1) + c] - radiance.pixels[3 * i + c]));
    if (i % width == 0 || member_of[i - 1] != object) continue;
    for (int c = 0; c < 3; ++c)
      d2[c].push_back(std::abs(radiance.pixels[3 * (i + 1) + c] - 2 * radiance.pixels[3 * i + c] +
                               radiance.pixels[3 * (i - 1) + c]));
  }
  if (members.empty() || d[0].size() < 16) return 0;
  mean /= double(members.size());
  auto median_sigma = [](std::vector<double>* v, double scale) {
    if (v->empty()) return 0.0;
    std::nth_element(v->begin(), v->begin() + v->size() / 2, v->end());
    return 1.4826 * (*v)[v->size() / 2] / scale;
  };
  double sigma = 0, sigma2 = 0;
  for (int c = 0; c < 3; ++c)
    sigma += median_sigma(&d[c], std::sqrt(2.0)), sigma2 += median_sigma(&d2[c], std::sqrt(6.0));
  if (sigma_out) *sigma_out = sigma / 3;
  if (curved_out)
    *curved_out = mean.sum() > 0 && d2[0].size() >= 16 ? sigma2 * std::sqrt(2 / M_PI) / mean.sum() : 0.0;
  return mean.sum() > 0 ? sigma * std::sqrt(2 / M_PI) / mean.sum() : 0.0;
}

// A texel's rd; the map's mean where the texel is unknown or unseen.
Eigen::Vector3d TexelRd(const TextureMap& map, int texel) {
  if (texel < 0 || !map.rd[texel].allFinite()) return map.mean;
  return map.rd[texel];
}

// Per entry of one object: the photo L and the predictors of its rungs.
struct ObjectData {
  std::vector<size_t> entries;  // into the SpecularView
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
                       const std::vector<Eigen::Vector3d>& D) {
  double radiosity = 0, lobe = 0, photo = 0;
  for (size_t j = 0; j < d.L.size(); ++j) {
    radiosity += (r.rd.cwiseProduct(d.S[j]) + r.rs.cwiseProduct(d.G[j])).cwiseAbs().sum();
    lobe += r.rs.cwiseProduct(D[j]).cwiseAbs().sum();
    photo += d.L[j].sum();
  }
  const double bias = photo > 0 ? (terms.bias * radiosity + kLobeBias * lobe) / photo : terms.bias;
  return terms.factor * std::max(terms.curved_noise, bias);
}

template <typename Predict>
Scores Score(const ObjectData& d, Predict predict) {
  Scores s;
  double photo = 0, diff = 0;
  for (size_t j = 0; j < d.L.size(); ++j) {
    const Eigen::Vector3d r = d.L[j] - predict(j);
    diff += r.cwiseAbs().sum();
    photo += d.L[j].sum();
  }
  s.sad = diff;
  s.error = photo > 0 ? diff / photo : 0.0;
  return s;
}

// BIC with Laplace-distributed residuals (the spec's error is L1, and the
// residuals of a good rung have a few large ones at edges and highlights,
// which a Gaussian criterion would let decide): -2 ln L = 2 n ln(2 b) + 2 n
// with b = SAD / n, so up to a constant 2 n ln(SAD / n) + k ln n.
double Bic(double sad, size_t n, int k) {
  return 2.0 * double(n) * std::log(std::max(sad, 1e-300) / double(n)) + k * std::log(double(n));
}

// min sum (L - a X - b Y)^2 over a, b >= 0, a + b <= 1 (one channel): the
// interior least-squares solution when feasible, else the best on the
// boundary (a = 0, b = 0, a + b = 1).
std::pair<double, double> TwoTermFit(double xx, double xy, double yy, double lx, double ly, double ll) {
  auto rss = [&](double a, double b) {
    return ll - 2 * a * lx - 2 * b * ly + a * a * xx + 2 * a * b * xy + b * b * yy;
  };
  const double det = xx * yy - xy * xy;
  if (det > 1e-12 * std::max(1e-300, xx * yy)) {
    const double a = (lx * yy - ly * xy) / det, b = (ly * xx - lx * xy) / det;
    if (a >= 0 && b >= 0 && a + b <= 1) return {a, b};
  }
  std::vector<std::pair<double, double>> candidates = {{0.0, yy > 0 ? std::clamp(ly / yy, 0.0, 1.0) : 0.0},
                                                       {xx > 0 ? std::clamp(lx / xx, 0.0, 1.0) : 0.0, 0.0}};
  // a + b = 1: b = 1 - a, minimise over a in [0, 1].
  const double dxx = xx - 2 * xy + yy;
  if (dxx > 0) {
    const double a = std::clamp((lx - ly - xy + yy) / dxx, 0.0, 1.0);
    candidates.push_back({a, 1 - a});
  }
  return *std::min_element(candidates.begin(), candidates.end(), [&](const auto& p, const auto& q) {
    return rss(p.first, p.second) < rss(q.first, q.second);
  });
}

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

// The isotropic Ward residual of one pixel (three channels):
//   r_c = (rd_c S_c + rs_c (D_c(alpha) + G_c) - L_c),
//   D_c(alpha) = sum_k w_k Ke_{k,c} f_s(l_k, v; alpha, alpha)  (core/inverse/specular.h)
// Parameters: rd[3], rs[3], log(alpha)[1] (alpha > 0 by construction).
// The isotropic lobe's radiance at one pixel, D_c = sum_s w_s Ke_c f(l_s, v;
// alpha), as a function of log alpha alone: its own autodiff cost function,
// so that the lobe's sum over samples carries a derivative of one
// component, not of all seven (WardResidual takes it through
// ceres::CostFunctionToFunctor).
struct IsotropicLobe {
  IsotropicLobe(const SpecularView& view, size_t k, const std::vector<Eigen::Vector3d>& Ke) {
    const WardFrame frame(view.normal[k], view.normal[k].unitOrthogonal());
    v = frame.ToLocal(view.view[k]);
    for (int s = view.offset[k]; s < view.offset[k + 1]; ++s) {
      l.push_back(frame.ToLocal(view.sample_direction[s].cast<double>()));
      wke.push_back(double(view.sample_weight[s]) * Ke[view.reflected.emitters[view.sample_slot[s]]]);
    }
  }
  template <typename T>
  bool operator()(const T* log_alpha, T* D) const {
    using std::exp;
    const T alpha = exp(log_alpha[0]);
    D[0] = D[1] = D[2] = T(0);
    for (size_t s = 0; s < l.size(); ++s) {
      const T f = WardSpecular(l[s], v, alpha, alpha);
      for (int c = 0; c < 3; ++c) D[c] += wke[s][c] * f;
    }
    return true;
  }
  Eigen::Vector3d v;
  std::vector<Eigen::Vector3d> l, wke;
};

// The isotropic Ward residual of one pixel: rd S + rs (D + G) - L per channel.
// Parameters: rd[3], rs[3], log(alpha)[1].
struct WardResidual {
  WardResidual(const SpecularView& view, size_t k, const Eigen::Vector3d& L, const Eigen::Vector3d& S,
               const Eigen::Vector3d& G, const std::vector<Eigen::Vector3d>& Ke)
      : L_(L),
        S_(S),
        G_(G),
        lobe_(new ceres::AutoDiffCostFunction<IsotropicLobe, 3, 1>(new IsotropicLobe(view, k, Ke))) {}
  template <typename T>
  bool operator()(const T* rd, const T* rs, const T* log_alpha, T* r) const {
    T D[3];
    if (!lobe_(log_alpha, D)) return false;
    for (int c = 0; c < 3; ++c) r[c] = rd[c] * S_[c] + rs[c] * (D[c] + G_[c]) - L_[c];
    return true;
  }
  static ceres::CostFunction* Create(const SpecularView& view, size_t k, const Eigen::Vector3d& L,
                                     const Eigen::Vector3d& S, const Eigen::Vector3d& G,
                                     const std::vector<Eigen::Vector3d>& Ke) {
    return new ceres::AutoDiffCostFunction<WardResidual, 3, 3, 3, 1>(new WardResidual(view, k, L, S, G, Ke));
  }
  const Eigen::Vector3d L_, S_, G_;
  ceres::CostFunctionToFunctor<3, 1> lobe_;
};

// rd_c + rs_c <= 1 (the spec's energy bound) as a one-sided penalty.
struct EnergyBound {
  template <typename T>
  bool operator()(const T* rd, const T* rs, T* r) const {
    for (int c = 0; c < 3; ++c) {
      const T excess = rd[c] + rs[c] - T(1);
      r[c] = excess > T(0) ? T(100) * excess : T(0);
    }
    return true;
  }
  static ceres::CostFunction* Create() {
    return new ceres::AutoDiffCostFunction<EnergyBound, 3, 3, 3>(new EnergyBound);
  }
};

// The Ward fits' bounds and solve: rd, rs in [0, 1] with rd + rs <= 1 (a
// one-sided penalty), each alpha in [0.005, 1] (log parameters).
void SolveWard(ceres::Problem* problem, double* rd, double* rs, double* log_alpha, int alphas) {
  problem->AddResidualBlock(EnergyBound::Create(), nullptr, rd, rs);
  for (int c = 0; c < 3; ++c) {
    problem->SetParameterLowerBound(rd, c, 0.0), problem->SetParameterUpperBound(rd, c, 1.0);
    problem->SetParameterLowerBound(rs, c, 0.0), problem->SetParameterUpperBound(rs, c, 1.0);
  }
  for (int c = 0; c < alphas; ++c)
    problem->SetParameterLowerBound(log_alpha, c, std::log(0.005)),
        problem->SetParameterUpperBound(log_alpha, c, 0.0);
  ceres::Solver::Options solver;
  solver.max_num_iterations = 50;
  // Stop once a step lowers the cost by less than 1e-4 of it: a change of
  // 5e-5 in the RMS residual, some thousand times below the image noise.
  // Ceres' default (1e-6) spent 30-40 more iterations creeping along the
  // rd >= 0 bound for a change of 0.03% in alpha (docs/ladder.md, "The ladder").
  solver.function_tolerance = 1e-4;
  // One thread: Ceres sums the threads' residual blocks in the order they
  // finish, so with more the fit would change from run to run; the objects
  // are climbed in parallel instead (RecoverMaterials).
  solver.num_threads = 1;
  solver.linear_solver_type = ceres::DENSE_QR;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, problem, &summary);
}

// SVD with the pseudo-inverse: a channel without highlight leaves rs and
// alpha poorly determined, which must widen their errors, not fail.
ceres::Covariance::Options WardCovarianceOptions() {
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;
  return options;
}

std::vector<Eigen::Vector3d> GlossyAll(const SpecularView& view, const ObjectData& d,
                                       const std::vector<Eigen::Vector3d>& Ke, double alpha,
                                       const std::vector<size_t>& subset) {
  std::vector<Eigen::Vector3d> D(d.L.size(), Eigen::Vector3d::Zero());
  tbb::parallel_for(size_t(0), subset.size(), [&](size_t t) {
    const size_t j = subset[t];
    D[j] = GlossyDirect(view, d.entries[j], Ke, alpha, alpha, view.normal[d.entries[j]].unitOrthogonal());
  });
  return D;
}

struct WardFit {
  Rung rung;
  Eigen::Vector3d rs_stderr = Eigen::Vector3d::Zero();
  double alpha_stderr = 0;
};

// Isotropic Ward: alpha by variable projection on a log grid (rd, rs linear
// for each alpha), then rd, rs, alpha refined together by Ceres (Huber loss
// at 3 sigma of the noise), on about 1000 pixels spread over the object.
// `seed`, an earlier climb's isotropic rung of this object (or null): its
// alpha joins the grid.
WardFit FitIsotropic(const SpecularView& view, const ObjectData& d, const std::vector<Eigen::Vector3d>& Ke,
                     double sigma, const ThresholdTerms& terms, const Rung* seed) {
  std::vector<size_t> subset;
  const size_t step = std::max<size_t>(1, d.L.size() / 1000);
  for (size_t j = 0; j < d.L.size(); j += step) subset.push_back(j);
  double best = 1e300, best_alpha = 0.1;
  Eigen::Vector3d rd0 = Eigen::Vector3d::Zero(), rs0 = Eigen::Vector3d::Zero();
  std::vector<double> grid;
  for (int g = 0; g <= 24; ++g) grid.push_back(0.01 * std::pow(60.0, g / 24.0));  // 0.01 .. 0.6
  if (seed && seed->model == "isotropic" && seed->alpha > 0) grid.push_back(seed->alpha);
  for (double alpha : grid) {
    const auto D = GlossyAll(view, d, Ke, alpha, subset);
    const auto [rd, rs] = FitTwo(
        d, [&](size_t j) { return d.S[j]; }, [&](size_t j) { return Eigen::Vector3d(D[j] + d.G[j]); },
        &subset);
    double rss = 0;
    for (size_t j : subset)
      rss += (d.L[j] - rd.cwiseProduct(d.S[j]) - rs.cwiseProduct(D[j] + d.G[j])).cwiseAbs().sum();
    if (rss < best) best = rss, best_alpha = alpha, rd0 = rd, rs0 = rs;
  }
  double rd[3] = {rd0[0], rd0[1], rd0[2]}, rs[3] = {rs0[0], rs0[1], rs0[2]}, log_alpha = std::log(best_alpha);
  ceres::Problem problem;
  const double huber = 3 * std::max(sigma, 1e-6);
  for (size_t j : subset)
    problem.AddResidualBlock(WardResidual::Create(view, d.entries[j], d.L[j], d.S[j], d.G[j], Ke),
                             new ceres::HuberLoss(huber), rd, rs, &log_alpha);
  SolveWard(&problem, rd, rs, &log_alpha, 1);

  WardFit out;
  out.rung.model = "isotropic";
  out.rung.parameters = 7;
  out.rung.rd = {rd[0], rd[1], rd[2]};
  out.rung.rs = {rs[0], rs[1], rs[2]};
  out.rung.alpha = std::exp(log_alpha);
  // Standard errors: Ceres' (J^T J)^-1 times the residual variance (pixels
  // treated as independent: a lower bound).
  double rss = 0;
  std::vector<size_t> all(d.L.size());
  for (size_t j = 0; j < all.size(); ++j) all[j] = j;
  const auto D = GlossyAll(view, d, Ke, out.rung.alpha, all);
  for (size_t j : subset)
    rss +=
        (d.L[j] - out.rung.rd.cwiseProduct(d.S[j]) - out.rung.rs.cwiseProduct(D[j] + d.G[j])).squaredNorm();
  const double variance = rss / std::max<double>(1, 3.0 * subset.size() - 7);
  ceres::Covariance covariance(WardCovarianceOptions());
  const std::vector<std::pair<const double*, const double*>> blocks = {{rs, rs}, {&log_alpha, &log_alpha}};
  if (covariance.Compute(blocks, &problem)) {
    double crs[9], ca;
    covariance.GetCovarianceBlock(rs, rs, crs);
    covariance.GetCovarianceBlock(&log_alpha, &log_alpha, &ca);
    for (int c = 0; c < 3; ++c) out.rs_stderr[c] = std::sqrt(std::max(0.0, crs[4 * c] * variance));
    out.alpha_stderr = out.rung.alpha * std::sqrt(std::max(0.0, ca * variance));
  }
  const Scores s = Score(d, [&](size_t j) {
    return Eigen::Vector3d(out.rung.rd.cwiseProduct(d.S[j]) + out.rung.rs.cwiseProduct(D[j] + d.G[j]));
  });
  out.rung.error = s.error;
  out.rung.bic = Bic(s.sad, 3 * d.L.size(), 7);
  out.rung.threshold = GlossyThreshold(d, terms, out.rung, D);
  return out;
}

// The anisotropic lobe's radiance at one pixel as a function of log(alpha_x,
// alpha_y)[2] and theta[1] alone, the direction x rotated by theta about the
// normal from the object's base tangent t0 (x = cos theta t0 + sin theta
// (n x t0)); as IsotropicLobe, its own autodiff cost function.
struct AnisotropicLobe {
  AnisotropicLobe(const SpecularView& view, size_t k, const Eigen::Vector3d& t0,
                  const std::vector<Eigen::Vector3d>& Ke) {
    const WardFrame frame(view.normal[k], t0);
    const Eigen::Vector3d v = frame.ToLocal(view.view[k]);
    for (int s = view.offset[k]; s < view.offset[k + 1]; ++s) {
      const Eigen::Vector3d l = frame.ToLocal(view.sample_direction[s].cast<double>());
      if (l.z() <= 0 || v.z() <= 0) continue;
      h.push_back(l + v);
      wke.push_back(double(view.sample_weight[s]) * Ke[view.reflected.emitters[view.sample_slot[s]]]);
    }
  }
  template <typename T>
  bool operator()(const T* log_alpha, const T* theta, T* D) const {
    using std::cos, std::exp, std::sin;
    const T ax = exp(log_alpha[0]), ay = exp(log_alpha[1]), c = cos(theta[0]), s = sin(theta[0]);
    D[0] = D[1] = D[2] = T(0);
    for (size_t k = 0; k < h.size(); ++k) {
      const T hx = c * h[k].x() + s * h[k].y(), hy = -s * h[k].x() + c * h[k].y();
      const T f = WardOfHalfVector(hx, hy, h[k].z(), h[k].squaredNorm(), ax, ay);
      for (int ch = 0; ch < 3; ++ch) D[ch] += wke[k][ch] * f;
    }
    return true;
  }
  std::vector<Eigen::Vector3d> h, wke;
};

// The anisotropic Ward residual of one pixel: as WardResidual, with the lobe
// of AnisotropicLobe. Parameters: rd[3], rs[3], log(alpha_x, alpha_y)[2], theta[1].
struct AnisotropicResidual {
  AnisotropicResidual(const SpecularView& view, size_t k, const Eigen::Vector3d& t0, const Eigen::Vector3d& L,
                      const Eigen::Vector3d& S, const Eigen::Vector3d& G,
                      const std::vector<Eigen::Vector3d>& Ke)
      : L_(L),
        S_(S),
        G_(G),
        lobe_(
            new ceres::AutoDiffCostFunction<AnisotropicLobe, 3, 2, 1>(new AnisotropicLobe(view, k, t0, Ke))) {
  }
  template <typename T>
  bool operator()(const T* rd, const T* rs, const T* log_alpha, const T* theta, T* r) const {
    T D[3];
    if (!lobe_(log_alpha, theta, D)) return false;
    for (int ch = 0; ch < 3; ++ch) r[ch] = rd[ch] * S_[ch] + rs[ch] * (D[ch] + G_[ch]) - L_[ch];
    return true;
  }
  const Eigen::Vector3d L_, S_, G_;
  ceres::CostFunctionToFunctor<3, 2, 1> lobe_;
};

struct AnisotropicFit {
  Rung rung;
  Eigen::Vector3d rs_stderr = Eigen::Vector3d::Zero();
  double ax_stderr = 0, ay_stderr = 0, theta_stderr_deg = 0;
  std::vector<std::pair<double, double>> curve;
};

Eigen::Vector3d Direction(const Eigen::Vector3d& n, const Eigen::Vector3d& t0, double theta) {
  return (std::cos(theta) * t0 + std::sin(theta) * n.cross(t0)).normalized();
}

// Anisotropic Ward: the direction by a search of its angle about the normal
// (METHOD.md, "Anisotropy direction": sampled every 7.5 degrees over -90..90,
// each with roughness ratios 1 to 8 about the isotropic fit's alpha, rd and
// rs by variable projection; the best error per angle is the curve kept for
// the report); then, at the best angle, both roughnesses on a log grid
// about the best pair (the ratios keep the isotropic fit's geometric mean,
// which a highlight elongated by anisotropy sets too low); then everything
// refined together by Ceres. `seed`, an earlier climb's anisotropic rung of
// this object (or null), is a start too when it fits better than the
// search's best: a re-climb after the diffuse objects were refined then
// starts next to its answer.
AnisotropicFit FitAnisotropic(const SpecularView& view, const ObjectData& d,
                              const std::vector<Eigen::Vector3d>& Ke, double sigma, const Rung& isotropic,
                              const ThresholdTerms& terms, const Rung* seed) {
  std::vector<size_t> subset;
  const size_t step = std::max<size_t>(1, d.L.size() / 1000);
  for (size_t j = 0; j < d.L.size(); j += step) subset.push_back(j);
  const Eigen::Vector3d n = view.normal[d.entries[0]], t0 = n.unitOrthogonal();
  AnisotropicFit out;
  double best = 1e300, best_theta = 0, best_ax = isotropic.alpha, best_ay = isotropic.alpha;
  Eigen::Vector3d rd0 = isotropic.rd, rs0 = isotropic.rs;
  // The subset's L1 error of the lobe (theta, ax, ay) with rd and rs by
  // variable projection, relative to the photo; the best is kept.
  std::vector<Eigen::Vector3d> D(d.L.size(), Eigen::Vector3d::Zero());
  auto try_lobe = [&](double theta, double ax, double ay) {
    const Eigen::Vector3d x = Direction(n, t0, theta);
    tbb::parallel_for(size_t(0), subset.size(), [&](size_t t) {
      const size_t j = subset[t];
      D[j] = GlossyDirect(view, d.entries[j], Ke, ax, ay, x);
    });
    const auto [rd, rs] = FitTwo(
        d, [&](size_t j) { return d.S[j]; }, [&](size_t j) { return Eigen::Vector3d(D[j] + d.G[j]); },
        &subset);
    double sad = 0, photo = 0;
    for (size_t j : subset) {
      sad += (d.L[j] - rd.cwiseProduct(d.S[j]) - rs.cwiseProduct(D[j] + d.G[j])).cwiseAbs().sum();
      photo += d.L[j].sum();
    }
    if (sad < best) best = sad, best_theta = theta, best_ax = ax, best_ay = ay, rd0 = rd, rs0 = rs;
    return sad / std::max(photo, 1e-300);
  };
  for (int a = 0; a < 24; ++a) {
    const double theta = (-90 + 7.5 * a) * M_PI / 180;
    double curve_best = 1e300;
    for (double q : {1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0})
      curve_best = std::min(curve_best,
                            try_lobe(theta, isotropic.alpha / std::sqrt(q), isotropic.alpha * std::sqrt(q)));
    out.curve.emplace_back(-90 + 7.5 * a, curve_best);
  }
  if (seed && seed->model == "anisotropic" && seed->alpha > 0 && seed->alpha_y > 0)
    try_lobe(std::atan2(seed->direction.dot(n.cross(t0)), seed->direction.dot(t0)), seed->alpha,
             seed->alpha_y);
  // Both roughnesses at the best angle, factors of 2^(1/2) then 2^(1/4) about the best.
  for (double f : {std::sqrt(2.0), std::pow(2.0, 0.25)}) {
    const double theta = best_theta, ax0 = best_ax, ay0 = best_ay;
    for (int i = -2; i <= 2; ++i)
      for (int j = -2; j <= 2; ++j)
        if (i || j)
          try_lobe(theta, std::clamp(ax0 * std::pow(f, i), 0.005, 1.0),
                   std::clamp(ay0 * std::pow(f, j), 0.005, 1.0));
  }
  double rd[3] = {rd0[0], rd0[1], rd0[2]}, rs[3] = {rs0[0], rs0[1], rs0[2]};
  double log_alpha[2] = {std::log(best_ax), std::log(best_ay)}, theta = best_theta;
  ceres::Problem problem;
  const double huber = 3 * std::max(sigma, 1e-6);
  for (size_t j : subset)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<AnisotropicResidual, 3, 3, 3, 2, 1>(
                                 new AnisotropicResidual(view, d.entries[j], t0, d.L[j], d.S[j], d.G[j], Ke)),
                             new ceres::HuberLoss(huber), rd, rs, log_alpha, &theta);
  SolveWard(&problem, rd, rs, log_alpha, 2);
  // The convention: alpha_x <= alpha_y (x the smoother axis, along the brushing).
  double ax = std::exp(log_alpha[0]), ay = std::exp(log_alpha[1]);
  if (ax > ay) std::swap(ax, ay), theta += M_PI / 2;
  out.rung.model = "anisotropic";
  out.rung.parameters = 9;
  out.rung.rd = {rd[0], rd[1], rd[2]};
  out.rung.rs = {rs[0], rs[1], rs[2]};
  out.rung.alpha = ax;
  out.rung.alpha_y = ay;
  out.rung.direction = Direction(n, t0, theta);
  tbb::parallel_for(size_t(0), d.L.size(), [&](size_t j) {
    D[j] = GlossyDirect(view, d.entries[j], Ke, ax, ay, out.rung.direction);
  });
  double rss = 0;
  for (size_t j : subset)
    rss +=
        (d.L[j] - out.rung.rd.cwiseProduct(d.S[j]) - out.rung.rs.cwiseProduct(D[j] + d.G[j])).squaredNorm();
  const double variance = rss / std::max<double>(1, 3.0 * subset.size() - 9);
  ceres::Covariance covariance(WardCovarianceOptions());
  if (covariance.Compute({{rs, rs}, {log_alpha, log_alpha}, {&theta, &theta}}, &problem)) {
    double crs[9], ca[4], ct;
    covariance.GetCovarianceBlock(rs, rs, crs);
    covariance.GetCovarianceBlock(log_alpha, log_alpha, ca);
    covariance.GetCovarianceBlock(&theta, &theta, &ct);
    for (int c = 0; c < 3; ++c) out.rs_stderr[c] = std::sqrt(std::max(0.0, crs[4 * c] * variance));
    const bool swapped = std::exp(log_alpha[0]) > std::exp(log_alpha[1]);
    out.ax_stderr = ax * std::sqrt(std::max(0.0, ca[swapped ? 3 : 0] * variance));
    out.ay_stderr = ay * std::sqrt(std::max(0.0, ca[swapped ? 0 : 3] * variance));
    out.theta_stderr_deg = std::sqrt(std::max(0.0, ct * variance)) * 180 / M_PI;
  }
  const Scores s = Score(d, [&](size_t j) {
    return Eigen::Vector3d(out.rung.rd.cwiseProduct(d.S[j]) + out.rung.rs.cwiseProduct(D[j] + d.G[j]));
  });
  out.rung.error = s.error;
  out.rung.bic = Bic(s.sad, 3 * d.L.size(), 9);
  out.rung.threshold = GlossyThreshold(d, terms, out.rung, D);
  return out;
}

// Climbs the ladder for one object from its diffuse rung (rd given), rung by
// rung, stopping at the first confirmed one. Every rung is fitted and scored
// on the pixels whose mirror direction sees something known (ObjectData::
// known) when there are at least `min_known` of them, else on all.
void ClimbLadder(const SpecularView& view, const ObjectData& all, const std::vector<Eigen::Vector3d>& Ke,
                 const Eigen::Vector3d& rd_diffuse, double sigma, const ThresholdTerms& terms,
                 size_t min_known, const TextureFrame* frame, const std::string& no_frame,
                 LadderObject* out) {
  const ObjectData known = all.Known();
  const ObjectData& d = known.L.size() >= min_known ? known : all;
  out->known_fraction = all.L.empty() ? 0.0 : double(known.L.size()) / double(all.L.size());
  const size_t n = 3 * d.L.size();
  // An earlier climb's Ward rungs (a re-climb with a refined diffuse
  // solution): starts for the fits.
  std::optional<Rung> seed_isotropic, seed_anisotropic;
  for (const Rung& r : out->rungs) {
    if (r.model == "isotropic") seed_isotropic = r;
    if (r.model == "anisotropic") seed_anisotropic = r;
  }
  out->rungs.clear();
  out->confirmed = false;
  out->chosen = -1;
  double lowest = 0;
  // Adds a rung; true when it is confirmed (under its threshold: the
  // object's, or the glossy rungs' own, and a lower BIC than every rung below it).
  auto add = [&](Rung r, const std::optional<Scores>& s) {
    if (s) r.error = s->error, r.bic = Bic(s->sad, n, r.parameters);
    out->rungs.push_back(r);
    if (out->rungs.size() == 1) {
      lowest = r.bic;
      return false;
    }
    if (r.error <= (r.threshold > 0 ? r.threshold : out->threshold) && r.bic < lowest) {
      out->chosen = int(out->rungs.size()) - 1;
      out->confirmed = true;
      return true;
    }
    lowest = std::min(lowest, r.bic);
    return false;
  };
  Rung diffuse;
  diffuse.model = "diffuse", diffuse.parameters = 3, diffuse.rd = rd_diffuse;
  add(diffuse, Score(d, [&](size_t j) { return Eigen::Vector3d(rd_diffuse.cwiseProduct(d.S[j])); }));

  Rung perfect;
  perfect.model = "specular", perfect.variant = "perfect", perfect.rs = Eigen::Vector3d::Ones();
  if (add(perfect, Score(d, [&](size_t j) { return d.R[j]; }))) return;

  Rung imperfect;
  imperfect.model = "specular", imperfect.variant = "imperfect", imperfect.parameters = 3;
  imperfect.rs =
      FitTwo(
          d, [](size_t) { return Eigen::Vector3d::Zero().eval(); }, [&](size_t j) { return d.R[j]; })
          .second;
  if (add(imperfect, Score(d, [&](size_t j) { return Eigen::Vector3d(imperfect.rs.cwiseProduct(d.R[j])); })))
    return;

  Rung both;
  both.model = "diffuse_specular", both.parameters = 6;
  std::tie(both.rd, both.rs) = FitTwo(
      d, [&](size_t j) { return d.S[j]; }, [&](size_t j) { return d.R[j]; });
  if (add(both, Score(d, [&](size_t j) {
            return Eigen::Vector3d(both.rd.cwiseProduct(d.S[j]) + both.rs.cwiseProduct(d.R[j]));
          })))
    return;

  const WardFit ward = FitIsotropic(view, d, Ke, sigma, terms,
                                    seed_isotropic ? &*seed_isotropic : nullptr);  // scored by the fit itself
  if (add(ward.rung, std::nullopt)) {
    out->rs_stderr = ward.rs_stderr, out->alpha_stderr = ward.alpha_stderr;
    return;
  }
  // A lobe to shape: the anisotropic search only where the isotropic lobe
  // explains at least a tenth of the diffuse rung's error (a poster or a
  // misregistered object gains nothing from it, and the search is the
  // ladder's costliest step).
  AnisotropicFit aniso;
  auto keep_aniso = [&] {
    out->rs_stderr = aniso.rs_stderr, out->alpha_stderr = aniso.ax_stderr;
    out->alpha_y_stderr = aniso.ay_stderr, out->direction_stderr_deg = aniso.theta_stderr_deg;
  };
  if (ward.rung.error < 0.9 * out->rungs[0].error) {
    aniso =
        FitAnisotropic(view, d, Ke, sigma, ward.rung, terms, seed_anisotropic ? &*seed_anisotropic : nullptr);
    out->angle_curve = aniso.curve;
    if (add(aniso.rung, std::nullopt)) {
      keep_aniso();
      return;
    }
  } else {
    out->untested =
        "the isotropic lobe explains almost nothing of the diffuse rung's error, so the anisotropic rung "
        "was not tried";
  }
  // Textured: rd per texel, fitted on all the object's pixels, scored as the
  // rungs below it. Not where a specular rung explains at least a tenth of
  // the diffuse rung's error (the anisotropic rule's tenth, the other way):
  // a texture would bake the reflection in.
  double specular_best = out->rungs[0].error;
  for (size_t r = 1; r < out->rungs.size(); ++r) specular_best = std::min(specular_best, out->rungs[r].error);
  if (specular_best < 0.9 * out->rungs[0].error) {
    out->untested +=
        std::string(out->untested.empty() ? "" : "; ") +
        "a specular rung explains more than a tenth of the diffuse rung's error, so the textured rung, "
        "which would take the reflection for a texture, was not tried";
  } else if (frame) {
    Rung textured;
    textured.model = "textured";
    textured.texture = std::make_shared<const TextureMap>(FitTexture(*frame, all.texel, all.L, all.S));
    textured.parameters = 3 * textured.texture->seen;
    textured.rd = textured.texture->mean;
    const TextureMap& map = *textured.texture;
    if (add(textured, Score(d, [&](size_t j) {
              return Eigen::Vector3d(TexelRd(map, d.texel[j]).cwiseProduct(d.S[j]));
            })))
      return;
  } else {
    out->untested +=
        std::string(out->untested.empty() ? "" : "; ") + "the textured rung was not tried: " + no_frame;
  }
  // None explains the pixels within the threshold: the rung of lowest BIC,
  // but above diffuse only when it removes more error than the threshold
  // itself (more than bias and noise could account for).
  out->chosen = 0;
  int best = 0;
  for (size_t r = 1; r < out->rungs.size(); ++r)
    if (out->rungs[r].bic < out->rungs[best].bic) best = int(r);
  if (best > 0 && out->rungs[0].error - out->rungs[best].error > out->threshold) out->chosen = best;
  if (out->rungs[out->chosen].model == "isotropic")
    out->rs_stderr = ward.rs_stderr, out->alpha_stderr = ward.alpha_stderr;
  if (out->rungs[out->chosen].model == "anisotropic") keep_aniso();
}

// The photo and predictors for the view's entries of each object.
std::vector<ObjectData> Gather(const ForwardModel& forward, const SpecularView& view,
                               const DiffuseRecovery& diffuse, size_t objects,
                               const std::vector<std::optional<TextureFrame>>& frames) {
  const Rigid3d world_from_cam = forward.cam_from_world().Inverse();
  const Mesh& mesh = forward.system().mesh();
  const auto R = ReflectedRadiance(forward, view, diffuse.final, diffuse.rho, diffuse.Ke);
  const PixelGeometry& g = forward.pixels();
  const size_t slots = g.emitters.size();
  std::vector<ObjectData> data(objects);
  for (size_t k = 0; k < view.pixels.size(); ++k) {
    const int o = view.object[k];
    if (o < 0 || view.normal[k].isZero()) continue;
    const size_t i = view.pixels[k];
    const Eigen::Vector3d H = diffuse.final.pixel_irradiance[i].cast<double>();
    Eigen::Vector3d direct = Eigen::Vector3d::Zero();
    for (size_t e = 0; e < slots; ++e)
      direct += M_PI * double(g.g[i * slots + e]) * diffuse.Ke[g.emitters[e]];
    ObjectData& d = data[o];
    d.entries.push_back(k);
    d.L.push_back(PixelOf(diffuse.radiance, i));
    d.S.push_back(H / M_PI);
    d.R.push_back(R[k]);
    d.G.push_back((H - direct).cwiseMax(0.0) / M_PI);
    // Its texel: the pixel centre's ray on the plane of the element it sees.
    int texel = -1;
    if (frames[o] && g.element[i] >= 0) {
      const Element& e = mesh.elements[g.element[i]];
      const auto ray = forward.camera().Unproject({double(i % g.width), double(i / g.width)});
      if (ray) {
        const Eigen::Vector3d dir = world_from_cam.R * *ray;
        const double den = dir.dot(e.normal);
        if (std::abs(den) > 1e-12) {
          const Eigen::Vector3d p =
              world_from_cam.t + (e.centroid - world_from_cam.t).dot(e.normal) / den * dir;
          if (const auto uv = frames[o]->Uv(p)) texel = frames[o]->Texel(*uv);
        }
      }
    }
    d.texel.push_back(texel);
    const int seen = view.reflected.object[k];
    d.known.push_back(
        seen < 0 || forward.scene().ObjectEmits(forward.scene().objects[seen]) ||
        (diffuse.objects[seen].model == "diffuse" &&
         (diffuse.objects[seen].pixels > 0 || diffuse.objects[seen].pixels_through_mirror > 0)));
  }
  return data;
}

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
  return (r.model == "specular" || r.model == "diffuse_specular") && r.rs.minCoeff() >= min_rs;
}

Eigen::Vector3d Predict(const Rung& r, const SpecularView& view, size_t k, const Eigen::Vector3d& S,
                        const Eigen::Vector3d& R, const Eigen::Vector3d& G,
                        const std::vector<Eigen::Vector3d>& Ke, int texel) {
  if (r.model == "isotropic")
    return r.rd.cwiseProduct(S) +
           r.rs.cwiseProduct(GlossyDirect(view, k, Ke, r.alpha, r.alpha, view.normal[k].unitOrthogonal()) +
                             G);
  if (r.model == "anisotropic")
    return r.rd.cwiseProduct(S) +
           r.rs.cwiseProduct(GlossyDirect(view, k, Ke, r.alpha, r.alpha_y, r.direction) + G);
  if (r.model == "textured") return TexelRd(*r.texture, texel).cwiseProduct(S);
  return r.rd.cwiseProduct(S) + r.rs.cwiseProduct(R);
}

}  // namespace

Recovery RecoverMaterials(const ForwardModel& forward, const Image& photo, const std::vector<uint8_t>& usable,
                          const DiffuseRecoveryOptions& diffuse_options, const LadderOptions& options,
                          const PhotometricReference* reference, const Progress& progress,
                          const PhotometricReference* paper) {
  options.Check();
  const Scene& scene = forward.scene();
  const PixelGeometry& g = forward.pixels();
  const size_t objects = scene.objects.size(), pixels = g.object.size();
  auto stage = [&](double from, double to) -> Progress {
    if (!progress) return {};
    return [=](double f) { return progress(from + (to - from) * f); };
  };
  Recovery out;
  auto keep_history = [&out] {
    out.round_start.push_back(int(out.error_per_iteration.size()));
    const DiffuseRecovery& d = out.diffuse;
    out.error_per_iteration.insert(out.error_per_iteration.end(), d.error_per_iteration.begin(),
                                   d.error_per_iteration.end());
    out.object_error_per_iteration.insert(out.object_error_per_iteration.end(),
                                          d.object_error_per_iteration.begin(),
                                          d.object_error_per_iteration.end());
  };
  const auto started = Clock::now();
  auto left = [&] { return options.seconds - SecondsSince(started); };
  out.diffuse =
      RecoverDiffuse(forward, photo, usable, diffuse_options, reference, stage(0.0, 0.4), nullptr, paper);
  const double diffuse_s = SecondsSince(started);
  keep_history();
  out.ladder.resize(objects);
  const Image& radiance = out.diffuse.radiance;

  // The forward model's bias where the answer is known: the tags' paper.
  out.bias = options.default_bias;
  out.bias_source = "default (no paper of known albedo seen)";
  // The relative L1 error left on the paper after its own least-squares
  // scale: the forward model's error in shape across the view (a global
  // scale error is absorbed by every object's rd alike, so it does not count).
  auto paper_error = [&](const DiffuseRecovery& diffuse) {
    double la = 0, aa = 0;
    for (size_t k = 0; k < paper->pixels.size(); ++k)
      for (int c = 0; c < 3; ++c) {
        const size_t i = paper->pixels[k];
        const double p = paper->albedo[k] * double(diffuse.final.pixel_irradiance[i][c]) / M_PI;
        la += diffuse.radiance.pixels[3 * i + c] * p, aa += p * p;
      }
    const double s = aa > 0 ? la / aa : 1.0;
    double diff = 0, sum = 0;
    for (size_t k = 0; k < paper->pixels.size(); ++k) {
      const size_t i = paper->pixels[k];
      for (int c = 0; c < 3; ++c) {
        const double L = diffuse.radiance.pixels[3 * i + c];
        diff += std::abs(L - s * paper->albedo[k] * double(diffuse.final.pixel_irradiance[i][c]) / M_PI);
        sum += L;
      }
    }
    return sum > 0 ? diff / sum : -1.0;
  };
  const bool has_paper = paper && !paper->pixels.empty() && paper->emission.empty();
  if (has_paper && paper_error(out.diffuse) >= 0) {
    out.bias = paper_error(out.diffuse);
    out.bias_source = "the tags' paper (" + std::to_string(paper->pixels.size()) + " pixels)";
  }

  std::vector<std::vector<size_t>> members(objects);
  for (size_t i = 0; i < pixels; ++i)
    if (usable[i] && g.object[i] >= 0 && g.element[i] >= 0 && g.front[i]) members[g.object[i]].push_back(i);
  // Each object's texture frame, for the textured rung.
  std::vector<std::optional<TextureFrame>> frames(objects);
  std::vector<std::string> no_frame(objects);
  for (size_t o = 0; o < objects; ++o)
    frames[o] = MakeTextureFrame(scene, int(o), forward.camera(), forward.cam_from_world(), members[o].size(),
                                 &no_frame[o]);
  std::vector<double> sigma(objects, 0), curved_noise(objects, 0);
  std::vector<size_t> candidates_pixels;
  std::vector<bool> candidate(objects, false);
  for (size_t o = 0; o < objects; ++o) {
    LadderObject& lo = out.ladder[o];
    const ObjectFit& f = out.diffuse.objects[o];
    if (f.model != "diffuse") continue;
    lo.noise = NoiseError(radiance, members[o], g.object, int(o), g.width, &sigma[o], &curved_noise[o]);
    lo.threshold = options.threshold_factor * std::max(lo.noise, out.bias);
    Rung diffuse;
    diffuse.model = "diffuse", diffuse.parameters = 3, diffuse.rd = f.rd, diffuse.error = f.error;
    lo.rungs = {diffuse};
    lo.chosen = 0;
    lo.confirmed = f.error <= lo.threshold;
    if (lo.confirmed) continue;
    candidate[o] = true;
    candidates_pixels.insert(candidates_pixels.end(), members[o].begin(), members[o].end());
  }
  // As few parameters, a better fit: an object that diffuse explains within
  // its threshold but a mirror explains better (perfect: no parameter;
  // imperfect: three, as many as diffuse) goes on up the ladder. Checked on
  // every 4th usable pixel (every n-th, so that at most kOverturnSample are
  // taken: two mean L1 errors compared, a few thousand pixels tell them
  // apart), where the mirror direction sees something known; after each
  // round, since what a mirror shows may have become known then. One object
  // at a time: its view and data are all that is held (issue 9's memory goal;
  // a view of every object's sample was most of recover's peak).
  auto overturn = [&]() {
    bool added = false;
    SpecularOptions mirror_only = options.specular;
    mirror_only.glossy = false;
    for (size_t o = 0; o < objects; ++o) {
      if (candidate[o] || out.diffuse.objects[o].model != "diffuse" || !out.ladder[o].confirmed) continue;
      std::vector<size_t> sample;
      const size_t stride = std::max<size_t>(4, (members[o].size() + kOverturnSample - 1) / kOverturnSample);
      for (size_t j = 0; j < members[o].size(); j += stride) sample.push_back(members[o][j]);
      if (sample.empty()) continue;
      const SpecularView mv = ComputeSpecularView(forward, sample, mirror_only);
      ObjectData k = std::move(Gather(forward, mv, out.diffuse, objects, frames)[o]);
      k.KeepKnown();
      if (k.L.size() < diffuse_options.min_pixels / 4) continue;
      const Eigen::Vector3d rd = out.diffuse.objects[o].rd;
      const Scores diffuse = Score(k, [&](size_t j) { return Eigen::Vector3d(rd.cwiseProduct(k.S[j])); });
      const Eigen::Vector3d rs =
          FitTwo(
              k, [](size_t) { return Eigen::Vector3d::Zero().eval(); }, [&](size_t j) { return k.R[j]; })
              .second;
      const Scores mirror = Score(k, [&](size_t j) { return Eigen::Vector3d(rs.cwiseProduct(k.R[j])); });
      if (mirror.error < diffuse.error) {
        LadderObject& lo = out.ladder[o];
        lo.confirmed = false;
        lo.overturned =
            "diffuse was within the threshold, but a mirror explains its pixels better with as many "
            "parameters (error " +
            std::to_string(mirror.error).substr(0, 5) + " vs " + std::to_string(diffuse.error).substr(0, 5) +
            " where what it reflects is known)";
        candidate[o] = true;
        candidates_pixels.insert(candidates_pixels.end(), members[o].begin(), members[o].end());
        added = true;
      }
    }
    return added;
  };

  SpecularOptions specular = options.specular;
  SpecularView view;
  // Objects already climbed with the current diffuse solution: a new round's
  // first climb redoes only the objects that joined (the view of a pixel does
  // not depend on which other pixels it is computed with).
  std::vector<bool> climbed(objects, false);
  // Climbs the candidates not yet climbed, seen in `on`, into `into`.
  auto climb_into = [&](const SpecularView& on, const DiffuseRecovery& diffuse,
                        std::vector<LadderObject>* into) {
    const std::vector<ObjectData> data = Gather(forward, on, diffuse, objects, frames);
    std::vector<size_t> climbing;
    for (size_t o = 0; o < objects; ++o)
      if (candidate[o] && !climbed[o] && !data[o].L.empty()) climbing.push_back(o);
    // The objects climb side by side: each writes only its own LadderObject,
    // and its fits are serial (SolveWard), so the result does not depend on
    // the thread count.
    tbb::parallel_for(
        size_t(0), climbing.size(),
        [&](size_t c) {
          const size_t o = climbing[c];
          const size_t cap = options.max_climb_pixels, count = data[o].L.size();
          const ObjectData sampled =
              cap > 0 && count > cap ? data[o].Every((count + cap - 1) / cap) : ObjectData();
          ClimbLadder(on, sampled.L.empty() ? data[o] : sampled, diffuse.Ke, diffuse.objects[o].rd, sigma[o],
                      {options.threshold_factor, out.bias, curved_noise[o]}, diffuse_options.min_pixels,
                      frames[o] ? &*frames[o] : nullptr, no_frame[o], &(*into)[o]);
        },
        tbb::simple_partitioner());
    return climbing;
  };
  double climb_s = 0;  // the last full climb's seconds
  auto climb = [&](const DiffuseRecovery& diffuse) {
    const auto start = Clock::now();
    for (size_t o : climb_into(view, diffuse, &out.ladder)) climbed[o] = true;
    climb_s = SecondsSince(start);
  };
  // A time limit: the ladder climbed at k = 2 on a sample of each
  // candidate's pixels (a quarter, at least the Ward fits' 1000, all of a
  // smaller object), so its Ward fits see as many pixels as the real
  // ones. Predicted at k: the pilot's view scaled by the pixels, both parts
  // by (k / 2)^2 (an upper bound: the mirror ray and the per-pixel work do
  // not grow with k); the ladder then costs the view, two climbs and a
  // diffuse recovery again (as the first one).
  auto plan_glossy = [&]() {
    const auto start = Clock::now();
    LadderPlan& plan = out.plan;
    plan.available_s = left();
    std::vector<size_t> sample;
    for (size_t o = 0; o < objects; ++o) {
      if (!candidate[o]) continue;
      const size_t n = members[o].size(), keep = std::min(n, std::max<size_t>(n / 4, 1000));
      const size_t stride = std::max<size_t>(1, n / std::max<size_t>(keep, 1));
      for (size_t j = 0; j < n; j += stride) sample.push_back(members[o][j]);
    }
    SpecularOptions pilot_options = options.specular;
    pilot_options.emitter_samples = kPilotGlossy;
    const SpecularView pilot = ComputeSpecularView(forward, sample, pilot_options);
    const double view_s =
        SecondsSince(start) * double(candidates_pixels.size()) / double(std::max<size_t>(sample.size(), 1));
    const auto climb_start = Clock::now();
    std::vector<LadderObject> scratch = out.ladder;
    climb_into(pilot, out.diffuse, &scratch);
    const double pilot_climb_s = SecondsSince(climb_start);
    plan.pilot_s = SecondsSince(start);
    plan.fits = false;
    for (int k : kGlossyChoices) {
      if (k > options.specular.emitter_samples) continue;
      const double scale = double(k * k) / (kPilotGlossy * kPilotGlossy);
      plan.glossy_samples = k;
      plan.predicted_s = scale * (view_s + 2 * pilot_climb_s) + diffuse_s;
      if (plan.predicted_s <= left()) {
        plan.fits = true;
        break;
      }
    }
    specular.emitter_samples = plan.glossy_samples;
  };
  // Rounds: climb with the current diffuse solution; then recover the
  // diffuse objects again with the specular ones held, the surfaces their
  // mirrors show observed there and the lamp's light they throw; climb again
  // with that solution. Another round only while objects join the climb.
  const std::vector<ObjectFit> first_round = out.diffuse.objects;
  MirrorLight light;
  double view_rate = 0;  // seconds a pixel of the view took (round 1)
  for (int round = 1; round <= 3; ++round) {
    const bool added = overturn();
    if (candidates_pixels.empty() || (round > 1 && !added)) break;
    if (options.seconds > 0 && round == 1) plan_glossy();
    const std::vector<size_t> joined = NotInView(view, candidates_pixels, pixels);
    // A later round costs the view of the pixels that joined and a diffuse
    // recovery (as the first); its climbs are guarded on their own.
    const double round_s = view_rate * double(joined.size()) + diffuse_s;
    if (options.seconds > 0 && round > 1 && round_s > left()) {
      const std::string times = "predicted " + std::to_string(round_s).substr(0, 4) + " s, " +
                                std::to_string(std::max(left(), 0.0)).substr(0, 4) + " s left";
      const std::string why = "the time budget left no room for round " + std::to_string(round) +
                              ", where it joined the climb (" + times + ")";
      out.plan.skipped.push_back("round " + std::to_string(round) + " (" + times + ")");
      for (size_t o = 0; o < objects; ++o)
        if (candidate[o] && out.ladder[o].rungs.size() == 1) out.ladder[o].cut = why;
      break;
    }
    // The view of the pixels that joined (a previous round's are kept).
    const auto view_start = Clock::now();
    AppendSpecularView(&view, ComputeSpecularView(forward, joined, specular));
    if (round == 1) view_rate = SecondsSince(view_start) / double(std::max<size_t>(joined.size(), 1));
    if (progress && !progress(0.4 + 0.15 * round)) throw Cancelled();
    climb(out.diffuse);
    DiffuseConstraints constraints;
    constraints.held.assign(objects, std::nullopt);
    bool any = false;
    for (size_t o = 0; o < objects; ++o)
      if (candidate[o] && out.ladder[o].chosen > 0)
        constraints.held[o] = out.ladder[o].rungs[out.ladder[o].chosen].rd, any = true;
    if (!any) continue;
    constraints.mirror_view = &view;
    std::vector<int> mirror_objects;
    for (size_t o = 0; o < objects; ++o)
      // Glossy objects too, as mirrors of their rs: the lobe blurs the
      // lamp's image (by about alpha radians) but moves the same power.
      if (candidate[o] && out.ladder[o].confirmed && out.ladder[o].chosen > 0 &&
          out.ladder[o].rungs[out.ladder[o].chosen].rs.maxCoeff() > 0) {
        mirror_objects.push_back(int(o));
        constraints.light_rs.push_back(out.ladder[o].rungs[out.ladder[o].chosen].rs);
      }
    for (size_t k = 0; k < view.pixels.size(); ++k) {
      const int o = view.object[k];
      if (o < 0 || !candidate[o] || out.ladder[o].chosen <= 0 || !out.ladder[o].confirmed) continue;
      const Rung& r = out.ladder[o].rungs[out.ladder[o].chosen];
      if (!IsMirror(r, options.min_mirror_rs)) continue;
      const int seen = view.reflected.object[k];
      if (seen < 0 || constraints.held[seen] || scene.ObjectEmits(scene.objects[seen])) continue;
      constraints.mirror_entries.push_back(k);
      constraints.mirror_rd.push_back(r.rd);
      constraints.mirror_rs.push_back(r.rs);
    }
    if (!mirror_objects.empty()) {
      light = ComputeMirrorLight(forward, mirror_objects);
      constraints.light = &light;
    }
    // The last round's render and radiance are not needed for the next: released
    // first, not held beside the new ones (recover's peak memory, issue 9).
    out.diffuse.final = ForwardResult();
    out.diffuse.radiance = Image();
    out.diffuse = RecoverDiffuse(forward, photo, usable, diffuse_options, reference, {}, &constraints, paper);
    keep_history();
    climbed.assign(objects, false);
    out.rounds = round + 1;
    // The held objects keep their first-round diffuse figures for the diffuse rung.
    for (size_t o = 0; o < objects; ++o)
      if (out.diffuse.objects[o].model == "held") {
        const size_t through = out.diffuse.objects[o].pixels_through_mirror;
        out.diffuse.objects[o] = first_round[o];
        out.diffuse.objects[o].pixels_through_mirror = through;
      }
    // The climb again with the refined solution, unless a time limit is
    // predicted short of it (its last climb's seconds): then the fits of the
    // climb before stand, on the earlier solution.
    if (options.seconds > 0 && climb_s > left())
      out.plan.skipped.push_back("the climb of round " + std::to_string(round) +
                                 " on the refined diffuse solution (" + std::to_string(climb_s).substr(0, 4) +
                                 " s the last time, " + std::to_string(std::max(left(), 0.0)).substr(0, 4) +
                                 " s were left)");
    else
      climb(out.diffuse);
  }
  // Where a confirmed diffuse object's highlight could not have shown.
  {
    // Over all the object's pixels: where the highlight would show may be
    // saturated (or at a contour), and then it could not be tested either.
    std::vector<uint8_t> sees(pixels, 0);
    tbb::parallel_for(size_t(0), pixels, [&](size_t i) {
      const int o = g.object[i];
      if (o >= 0 && g.front[i] && !candidate[o] && out.diffuse.objects[o].model == "diffuse")
        sees[i] = MirrorSeesEmitter(forward, i);
    });
    std::vector<bool> seen_usable(objects, false);
    for (size_t i = 0; i < pixels; ++i)
      if (sees[i]) {
        out.ladder[g.object[i]].highlight_visible = true;
        if (usable[i]) seen_usable[g.object[i]] = true;
      }
    for (size_t o = 0; o < objects; ++o) {
      LadderObject& lo = out.ladder[o];
      if (candidate[o] || out.diffuse.objects[o].model != "diffuse" || !lo.confirmed) continue;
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

  // The synthetic image: the specular objects' rungs on all their pixels.
  out.image = out.diffuse.final.image;
  std::vector<size_t> all;
  for (size_t i = 0; i < pixels; ++i) {
    const int o = g.object[i];
    if (o >= 0 && candidate[o] && out.ladder[o].chosen > 0 && g.front[i]) all.push_back(i);
  }
  if (!all.empty()) {
    // The rounds' view, and the pixels it lacks (not usable: contours, saturated).
    SpecularView full = std::move(view);
    AppendSpecularView(&full, ComputeSpecularView(forward, NotInView(full, all, pixels), specular));
    const std::vector<ObjectData> data = Gather(forward, full, out.diffuse, objects, frames);
    for (size_t o = 0; o < objects; ++o) {
      const ObjectData& d = data[o];
      if (d.L.empty() || !candidate[o] || out.ladder[o].chosen <= 0) continue;
      const Rung& r = out.ladder[o].rungs[out.ladder[o].chosen];
      for (size_t j = 0; j < d.L.size(); ++j) {
        const size_t k = d.entries[j], i = full.pixels[k];
        const Eigen::Vector3d L = Predict(r, full, k, d.S[j], d.R[j], d.G[j], out.diffuse.Ke, d.texel[j]);
        for (int c = 0; c < 3; ++c) out.image.pixels[3 * i + c] = float(L[c]);
      }
    }
  }
  return out;
}

}  // namespace lumiere
