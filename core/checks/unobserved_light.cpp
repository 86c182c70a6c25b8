#include "core/checks/unobserved_light.h"

#include <cmath>

namespace lumiere {

UnobservedSensitivity MeasureUnobservedSensitivity(const ForwardModel& forward,
                                                   const DiffuseRecovery& recovery,
                                                   const std::vector<size_t>& guessed) {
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
  std::vector<Eigen::Vector3d> dH(objects, Eigen::Vector3d::Zero()), H(objects, Eigen::Vector3d::Zero());
  for (int i = 0; i < n; ++i) {
    const Element& e = mesh.elements[i];
    if (!observed(e.object)) continue;
    Eigen::Vector3d dh = Eigen::Vector3d::Zero();
    for (int u : unseen) dh += double(system.F(i, u)) * dB[u];
    dH[e.object] += e.area * dh;
    H[e.object] += e.area * solution.H[i];
  }
  for (size_t o = 0; o < objects; ++o) {
    if (!observed(o)) continue;
    double squares = 0;
    for (int c = 0; c < 3; ++c)
      if (H[o][c] > 0) squares += std::pow(recovery.objects[o].rd[c] * dH[o][c] / H[o][c], 2);
    out.rd_error[o] = std::sqrt(squares / 3.0);
  }
  return out;
}

}  // namespace lumiere
