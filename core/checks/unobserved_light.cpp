#include "core/checks/unobserved_light.h"

#include <cmath>
#include <map>

namespace lumiere {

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
  std::vector<Eigen::Vector3d> dH(objects, Eigen::Vector3d::Zero()), H(objects, Eigen::Vector3d::Zero());
  std::vector<std::map<int, double>> from(objects);  // per observed object: each unobserved one's share of dH
  for (int i = 0; i < n; ++i) {
    const Element& e = mesh.elements[i];
    if (!observed(e.object)) continue;
    for (int u : unseen) {
      const Eigen::Vector3d dh = double(system.F(i, u)) * dB[u];
      dH[e.object] += e.area * dh;
      from[e.object][mesh.elements[u].object] += e.area * dh.sum();
    }
    H[e.object] += e.area * solution.H[i];
  }
  out.largest_source.assign(objects, -1);
  for (size_t o = 0; o < objects; ++o) {
    double most = 0;
    for (const auto& [u, share] : from[o])
      if (share > most) most = share, out.largest_source[o] = u;
  }
  // Where the paper sets the scale, every rd is the object's photo over its
  // irradiance times the paper's irradiance over its photo: the guess moves
  // each rd by its own relative change less the paper's (the paper's
  // pixels' elements, each pixel once).
  Eigen::Vector3d paper = Eigen::Vector3d::Zero();
  if (scale_reference) {
    const std::vector<int>& element = forward.pixels().element;
    Eigen::Vector3d dh = Eigen::Vector3d::Zero(), h = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> cache(n, Eigen::Vector3d::Constant(-1));
    for (size_t p : scale_reference->pixels) {
      const int e = p < element.size() ? element[p] : -1;
      if (e < 0 || e >= n) continue;
      if (cache[e][0] < 0) cache[e] = moved(e);
      dh += cache[e], h += solution.H[e];
    }
    for (int c = 0; c < 3; ++c) paper[c] = h[c] > 0 ? dh[c] / h[c] : 0.0;
  }
  for (size_t o = 0; o < objects; ++o) {
    if (!observed(o)) continue;
    double squares = 0;
    for (int c = 0; c < 3; ++c)
      if (H[o][c] > 0) squares += std::pow(recovery.objects[o].rd[c] * (dH[o][c] / H[o][c] - paper[c]), 2);
    out.rd_error[o] = std::sqrt(squares / 3.0);
  }
  return out;
}

}  // namespace lumiere
