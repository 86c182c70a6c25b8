#include "core/checks/unobserved_light.h"

#include <cmath>

namespace lumiere {
namespace {

// d ln s of the scale the paper sets, as the guess moves (core/checks/
// unobserved_light.h): r_p / (1 - beta_p), one number over the paper's
// pixels (each pixel's element) and channels. `moved(e)`: element e's
// irradiance change; `from_observed(e)`: the irradiance the observed
// surfaces give it.
template <typename Moved, typename FromObserved>
double ScaleMoves(const std::vector<int>& element, const RadiositySolution& solution,
                  const PhotometricReference& paper, const Moved& moved, const FromObserved& from_observed) {
  const int n = int(solution.H.size());
  double dh = 0, h = 0, h_obs = 0;
  std::vector<int> seen(n, 0);
  std::vector<double> dh_of(n, 0), h_obs_of(n, 0);
  for (size_t p : paper.pixels) {
    const int e = p < element.size() ? element[p] : -1;
    if (e < 0 || e >= n) continue;
    if (!seen[e]) seen[e] = 1, dh_of[e] = moved(e).sum(), h_obs_of[e] = from_observed(e).sum();
    dh += dh_of[e], h += solution.H[e].sum(), h_obs += h_obs_of[e];
  }
  return h > 0 && h_obs < h ? (dh / h) / (1 - h_obs / h) : 0.0;
}

// Per object, the unobserved object of largest share in `from` (per object,
// per slot of `guessed`), -1 none.
std::vector<int> LargestSources(const std::vector<std::vector<double>>& from,
                                const std::vector<size_t>& guessed, const std::vector<int>& slot) {
  std::vector<int> out(from.size(), -1);
  for (size_t o = 0; o < from.size(); ++o) {
    double most = 0;
    for (size_t u : guessed)
      if (!from[o].empty() && from[o][size_t(slot[u])] > most)
        most = from[o][size_t(slot[u])], out[o] = int(u);
  }
  return out;
}

}  // namespace

UnobservedSensitivity MeasureUnobservedSensitivity(const ForwardModel& forward,
                                                   const DiffuseRecovery& recovery,
                                                   const std::vector<size_t>& guessed,
                                                   const PhotometricReference* scale_reference) {
  UnobservedSensitivity out;
  const size_t objects = recovery.objects.size();
  out.rd_error.assign(objects, 0.0);
  const RadiositySystem& system = forward.system();
  const RadiositySolution& solution = recovery.final.radiosity;
  const int n = system.size();
  if (guessed.empty() || solution.H.size() != size_t(n)) return out;
  const Scene& scene = forward.scene();
  auto observed = [&](size_t o) { return recovery.objects[o].role == ObjectRole::kDiffuse; };
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), square = Eigen::Vector3d::Zero();
  double area = 0, area_squared = 0;
  for (size_t o = 0; o < objects; ++o)
    if (observed(o)) {
      const double a = scene.objects[o].Area();
      mean += a * recovery.rho[o], square += a * recovery.rho[o].cwiseProduct(recovery.rho[o]), area += a;
      area_squared += a * a;
    }
  if (!(area > 0)) return out;
  mean /= area, square /= area;
  // The spread of the surfaces the observed ones are a sample of: their
  // weighted variance with Bessel's correction for the effective number of
  // objects, n_eff = (sum a)^2 / sum a^2 (the variance of a few is an
  // underestimate: n / (n - 1) for n objects of equal area). Without it the
  // 40 x 30 photo's floor was predicted 0.019 for a measured 0.0206.
  // One object tells nothing of the spread: then that of rd uniform on [0, 1].
  const bool one = area * area <= area_squared * (1 + 1e-9);
  out.spread = one ? Eigen::Vector3d::Constant(std::sqrt(1.0 / 12)).eval()
                   : ((square - mean.cwiseProduct(mean)) / (1.0 - area_squared / (area * area)))
                         .cwiseMax(0.0)
                         .cwiseSqrt()
                         .eval();
  out.measured = true;
  out.paper_scale = scale_reference != nullptr;
  const Mesh& mesh = system.mesh();
  std::vector<uint8_t> is_guessed(objects, 0);
  for (size_t o : guessed) is_guessed[o] = 1;
  std::vector<int> unseen;  // the guessed objects' elements
  for (int e = 0; e < n; ++e)
    if (is_guessed[mesh.elements[e].object]) unseen.push_back(e);
  // The guess moved by d for every unobserved object at once (they all take
  // the same mean, so their errors go together): the unobserved radiosity by
  // dB_u = d H_u + rho_u sum_u' F_uu' dB_u' (their irradiance, and their light
  // on each other; Gauss-Seidel, a few sweeps converge it), and each observed
  // element's irradiance by sum_u F_iu dB_u. The observed objects' radiosity
  // stays: their pixels pin it.
  std::vector<Eigen::Vector3d> dB(n, Eigen::Vector3d::Zero());
  for (int sweep = 0; sweep < 8; ++sweep)
    for (int u : unseen) {
      Eigen::Vector3d h = Eigen::Vector3d::Zero();
      for (int v : unseen) h += double(system.F(u, v)) * dB[v];
      dB[u] = out.spread.cwiseProduct(solution.H[u]) + recovery.rho[mesh.elements[u].object].cwiseProduct(h);
    }
  auto moved = [&](int i) {
    Eigen::Vector3d dh = Eigen::Vector3d::Zero();
    for (int u : unseen) dh += double(system.F(i, u)) * dB[u];
    return dh;
  };
  // Where the paper sets the scale s, the observed objects' radiosity is
  // pinned at pi photo x s, so it moves with s; the irradiance it gives
  // (per element, from the observed elements) is H_obs.
  std::vector<int> observed_elements;
  if (scale_reference)
    for (int j = 0; j < n; ++j)
      if (observed(mesh.elements[j].object)) observed_elements.push_back(j);
  auto from_observed = [&](int i) {
    Eigen::Vector3d h = Eigen::Vector3d::Zero();
    for (int j : observed_elements) h += double(system.F(i, j)) * solution.B[j];
    return h;
  };
  // The unobserved objects, each a slot: which of them moves an observed
  // object's light most (the one to photograph).
  std::vector<int> slot(objects, -1);
  int slots = 0;
  for (size_t o : guessed) slot[o] = slots++;
  std::vector<Eigen::Vector3d> dH(objects, Eigen::Vector3d::Zero()), H(objects, Eigen::Vector3d::Zero()),
      H_obs(objects, Eigen::Vector3d::Zero());
  std::vector<std::vector<double>> from(objects);  // per observed object, per slot: its share of dH
  for (int i = 0; i < n; ++i) {
    const Element& e = mesh.elements[i];
    if (!observed(e.object)) continue;
    std::vector<double>& share = from[e.object];
    share.resize(size_t(slots), 0.0);
    for (int u : unseen) {
      const Eigen::Vector3d dh = double(system.F(i, u)) * dB[u];
      dH[e.object] += e.area * dh;
      share[size_t(slot[mesh.elements[u].object])] += e.area * dh.sum();
    }
    H[e.object] += e.area * solution.H[i];
    if (scale_reference) H_obs[e.object] += e.area * from_observed(i);
  }
  out.largest_source = LargestSources(from, guessed, slot);
  // Without the paper's scale, rd = pi photo / H moves by -r (r = dH / H).
  // With it, the scale follows the paper's irradiance (one number over its
  // pixels and channels): d ln s = r_p + beta_p d ln s, beta the share of
  // the irradiance that observed surfaces give, so d ln s = r_p / (1 -
  // beta_p); and each rd moves by d ln s - (r + beta d ln s) = (1 - beta)
  // d ln s - r. (First order; the unobserved surfaces' own answer to the
  // scale is left out.)
  const double scale_moves =
      scale_reference ? ScaleMoves(forward.pixels().element, solution, *scale_reference, moved, from_observed)
                      : 0.0;
  for (size_t o = 0; o < objects; ++o) {
    if (!observed(o)) continue;
    double squares = 0;
    for (int c = 0; c < 3; ++c)
      if (H[o][c] > 0) {
        const double beta = H_obs[o][c] / H[o][c];
        squares += std::pow(recovery.objects[o].rd[c] * ((1 - beta) * scale_moves - dH[o][c] / H[o][c]), 2);
      }
    out.rd_error[o] = std::sqrt(squares / 3.0);
  }
  return out;
}

}  // namespace lumiere
