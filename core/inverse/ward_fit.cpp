// The Ward rungs' fits (core/inverse/ward_fit.h): the lobes as Ceres
// residuals, the fits' solver settings, and the two fits.
#include "core/inverse/ward_fit.h"

#include <ceres/ceres.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/inverse/ward.h"

namespace lumiere {
namespace {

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
// one-sided penalty), each alpha in [kWardAlphaMin, kWardAlphaMax] (log parameters).
// Returns whether the solution is usable: Ceres finished on finite values.
// An unusable one gets no covariance (Ceres' SVD of a non-finite Jacobian
// does not return) and no standard errors.
bool SolveWard(ceres::Problem* problem, double* rd, double* rs, double* log_alpha, int alphas) {
  problem->AddResidualBlock(EnergyBound::Create(), nullptr, rd, rs);
  for (int c = 0; c < 3; ++c) {
    problem->SetParameterLowerBound(rd, c, 0.0), problem->SetParameterUpperBound(rd, c, 1.0);
    problem->SetParameterLowerBound(rs, c, 0.0), problem->SetParameterUpperBound(rs, c, 1.0);
  }
  for (int c = 0; c < alphas; ++c)
    problem->SetParameterLowerBound(log_alpha, c, std::log(kWardAlphaMin)),
        problem->SetParameterUpperBound(log_alpha, c, std::log(kWardAlphaMax));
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
  bool finite = std::isfinite(summary.final_cost);
  for (int c = 0; c < 3; ++c) finite = finite && std::isfinite(rd[c]) && std::isfinite(rs[c]);
  for (int c = 0; c < alphas; ++c) finite = finite && std::isfinite(log_alpha[c]);
  return finite && summary.IsSolutionUsable();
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

}  // namespace

// Isotropic Ward: alpha by variable projection on a log grid (rd, rs linear
// for each alpha), then rd, rs, alpha refined together by Ceres (Huber loss
// at 3 sigma of the noise), on about 1000 pixels spread over the object.
// `seed`, an earlier climb's isotropic rung of this object (or null): its
// alpha joins the grid.
Rung FitIsotropic(const SpecularView& view, const ObjectData& d, const std::vector<Eigen::Vector3d>& Ke,
                  double sigma, const ThresholdTerms& terms, const Rung* seed, const RoomLight* room,
                  ObjectData* with_room) {
  std::vector<size_t> subset;
  const size_t step = std::max<size_t>(1, d.L.size() / 1000);
  for (size_t j = 0; j < d.L.size(); j += step) subset.push_back(j);
  double best = 1e300, best_alpha = 0.1;
  Eigen::Vector3d rd0 = Eigen::Vector3d::Zero(), rs0 = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> best_room;  // the room's light at the best grid alpha
  std::vector<double> grid;
  for (int g = 0; g <= 24; ++g) grid.push_back(0.01 * std::pow(60.0, g / 24.0));  // 0.01 .. 0.6
  if (seed && seed->kind == RungKind::kIsotropic && seed->alpha > 0) grid.push_back(seed->alpha);
  for (double alpha : grid) {
    const auto D = GlossyAll(view, d, Ke, alpha, subset);
    std::vector<Eigen::Vector3d> at_alpha;
    if (room) at_alpha = (*room)(alpha, d, subset);
    const std::vector<Eigen::Vector3d>& E = room ? at_alpha : d.G;
    const auto [rd, rs] = FitTwo(
        d, [&](size_t j) { return d.S[j]; }, [&](size_t j) { return Eigen::Vector3d(D[j] + E[j]); }, &subset);
    double rss = 0;
    for (size_t j : subset)
      rss += (d.L[j] - rd.cwiseProduct(d.S[j]) - rs.cwiseProduct(D[j] + E[j])).cwiseAbs().sum();
    if (rss < best) best = rss, best_alpha = alpha, rd0 = rd, rs0 = rs, best_room = std::move(at_alpha);
  }
  const std::vector<Eigen::Vector3d>& G = room ? best_room : d.G;
  double rd[3] = {rd0[0], rd0[1], rd0[2]}, rs[3] = {rs0[0], rs0[1], rs0[2]}, log_alpha = std::log(best_alpha);
  ceres::Problem problem;
  const double huber = 3 * std::max(sigma, 1e-6);
  for (size_t j : subset)
    problem.AddResidualBlock(WardResidual::Create(view, d.entries[j], d.L[j], d.S[j], G[j], Ke),
                             new ceres::HuberLoss(huber), rd, rs, &log_alpha);
  const bool usable = SolveWard(&problem, rd, rs, &log_alpha, 1);

  Rung out;
  out.kind = RungKind::kIsotropic;
  out.parameters = 7;
  out.rd = {rd[0], rd[1], rd[2]};
  out.rs = {rs[0], rs[1], rs[2]};
  out.alpha = std::exp(log_alpha);
  std::vector<size_t> all(d.L.size());
  for (size_t j = 0; j < all.size(); ++j) all[j] = j;
  // The room's light at the fit's alpha, on every pixel.
  ObjectData own;
  ObjectData& room_data = with_room ? *with_room : own;
  if (room) {
    room_data = d;
    room_data.G = (*room)(out.alpha, d, all);
  }
  const ObjectData& dr = room ? room_data : d;
  // Standard errors: Ceres' (J^T J)^-1 times the residual variance (pixels
  // treated as independent: a lower bound).
  double rss = 0;
  const auto D = GlossyAll(view, dr, Ke, out.alpha, all);
  for (size_t j : subset)
    rss += (dr.L[j] - out.rd.cwiseProduct(dr.S[j]) - out.rs.cwiseProduct(D[j] + dr.G[j])).squaredNorm();
  const double variance = rss / std::max<double>(1, 3.0 * subset.size() - 7);
  ceres::Covariance covariance(WardCovarianceOptions());
  const std::vector<std::pair<const double*, const double*>> blocks = {{rs, rs}, {&log_alpha, &log_alpha}};
  if (usable && std::isfinite(variance) && covariance.Compute(blocks, &problem)) {
    double crs[9], ca;
    covariance.GetCovarianceBlock(rs, rs, crs);
    covariance.GetCovarianceBlock(&log_alpha, &log_alpha, &ca);
    for (int c = 0; c < 3; ++c) out.rs_stderr[c] = std::sqrt(std::max(0.0, crs[4 * c] * variance));
    out.alpha_stderr = out.alpha * std::sqrt(std::max(0.0, ca * variance));
  }
  const Scores s = Score(dr, [&](size_t j) {
    return Eigen::Vector3d(out.rd.cwiseProduct(dr.S[j]) + out.rs.cwiseProduct(D[j] + dr.G[j]));
  });
  // A fit Ceres could not finish is never accepted.
  out.error = usable ? s.error : std::numeric_limits<double>::infinity();
  out.bic = Bic(s.sad, 3 * dr.L.size(), 7);
  out.threshold = GlossyThreshold(dr, terms, out, D);
  out.peak = Peak(dr, out.rd, out.rs, D);
  return out;
}

namespace {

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

// The unit tangent at angle theta from t0 about the normal n.
Eigen::Vector3d Direction(const Eigen::Vector3d& n, const Eigen::Vector3d& t0, double theta) {
  return (std::cos(theta) * t0 + std::sin(theta) * n.cross(t0)).normalized();
}

}  // namespace

// Anisotropic Ward: the direction by a search of its angle about the normal
// (docs/method.md, "Anisotropy direction": sampled every 7.5 degrees over -90..90,
// each with roughness ratios 1 to 8 about the isotropic fit's alpha, rd and
// rs by variable projection; the best error per angle is the curve kept for
// the report); then, at the best angle, both roughnesses on a log grid
// about the best pair (the ratios keep the isotropic fit's geometric mean,
// which a highlight elongated by anisotropy sets too low); then everything
// refined together by Ceres. `seed`, an earlier climb's anisotropic rung of
// this object (or null), is a start too when it fits better than the
// search's best: a re-climb after the diffuse objects were refined then
// starts next to its answer.
Rung FitAnisotropic(const SpecularView& view, const ObjectData& d, const std::vector<Eigen::Vector3d>& Ke,
                    double sigma, const Rung& isotropic, const ThresholdTerms& terms, const Rung* seed) {
  std::vector<size_t> subset;
  const size_t step = std::max<size_t>(1, d.L.size() / 1000);
  for (size_t j = 0; j < d.L.size(); j += step) subset.push_back(j);
  const Eigen::Vector3d n = view.normal[d.entries[0]], t0 = n.unitOrthogonal();
  Rung out;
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
    out.angle_curve.emplace_back(-90 + 7.5 * a, curve_best);
  }
  if (seed && seed->kind == RungKind::kAnisotropic && seed->alpha > 0 && seed->alpha_y > 0)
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
  const bool usable = SolveWard(&problem, rd, rs, log_alpha, 2);
  // The convention: alpha_x <= alpha_y (x the smoother axis, along the brushing).
  double ax = std::exp(log_alpha[0]), ay = std::exp(log_alpha[1]);
  if (ax > ay) std::swap(ax, ay), theta += M_PI / 2;
  out.kind = RungKind::kAnisotropic;
  out.parameters = 9;
  out.rd = {rd[0], rd[1], rd[2]};
  out.rs = {rs[0], rs[1], rs[2]};
  out.alpha = ax;
  out.alpha_y = ay;
  out.direction = Direction(n, t0, theta);
  tbb::parallel_for(size_t(0), d.L.size(),
                    [&](size_t j) { D[j] = GlossyDirect(view, d.entries[j], Ke, ax, ay, out.direction); });
  double rss = 0;
  for (size_t j : subset)
    rss += (d.L[j] - out.rd.cwiseProduct(d.S[j]) - out.rs.cwiseProduct(D[j] + d.G[j])).squaredNorm();
  const double variance = rss / std::max<double>(1, 3.0 * subset.size() - 9);
  ceres::Covariance covariance(WardCovarianceOptions());
  if (usable && std::isfinite(variance) &&
      covariance.Compute({{rs, rs}, {log_alpha, log_alpha}, {&theta, &theta}}, &problem)) {
    double crs[9], ca[4], ct;
    covariance.GetCovarianceBlock(rs, rs, crs);
    covariance.GetCovarianceBlock(log_alpha, log_alpha, ca);
    covariance.GetCovarianceBlock(&theta, &theta, &ct);
    for (int c = 0; c < 3; ++c) out.rs_stderr[c] = std::sqrt(std::max(0.0, crs[4 * c] * variance));
    const bool swapped = std::exp(log_alpha[0]) > std::exp(log_alpha[1]);
    out.alpha_stderr = ax * std::sqrt(std::max(0.0, ca[swapped ? 3 : 0] * variance));
    out.alpha_y_stderr = ay * std::sqrt(std::max(0.0, ca[swapped ? 0 : 3] * variance));
    out.direction_stderr_deg = std::sqrt(std::max(0.0, ct * variance)) * 180 / M_PI;
  }
  const Scores s = Score(d, [&](size_t j) {
    return Eigen::Vector3d(out.rd.cwiseProduct(d.S[j]) + out.rs.cwiseProduct(D[j] + d.G[j]));
  });
  // A fit Ceres could not finish is never accepted.
  out.error = usable ? s.error : std::numeric_limits<double>::infinity();
  out.bic = Bic(s.sad, 3 * d.L.size(), 9);
  out.threshold = GlossyThreshold(d, terms, out, D);
  out.peak = Peak(d, out.rd, out.rs, D);
  return out;
}

}  // namespace lumiere
