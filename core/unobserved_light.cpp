#include "core/unobserved_light.h"

#include <algorithm>
#include <cmath>

namespace lumiere {

UnobservedSensitivity MeasureUnobservedSensitivity(const ForwardModel& forward, const DiffuseRecovery& recovery,
                                                   const std::vector<uint8_t>& usable,
                                                   const std::vector<size_t>& guessed) {
  UnobservedSensitivity out;
  const size_t objects = recovery.objects.size();
  out.rd_error.assign(objects, 0.0);
  if (guessed.empty()) return out;
  const Scene& scene = forward.scene();
  auto observed = [&](size_t o) { return recovery.objects[o].model == "diffuse"; };
  Eigen::Vector3d mean = Eigen::Vector3d::Zero(), square = Eigen::Vector3d::Zero();
  double area = 0;
  for (size_t o = 0; o < objects; ++o)
    if (observed(o)) {
      const double a = scene.objects[o].Area();
      mean += a * recovery.rho[o], square += a * recovery.rho[o].cwiseProduct(recovery.rho[o]), area += a;
    }
  if (!(area > 0)) return out;
  mean /= area, square /= area;
  out.spread = (square - mean.cwiseProduct(mean)).cwiseMax(0.0).cwiseSqrt();
  out.measured = true;
  // Each observed object's summed irradiance over its usable pixels, with
  // the guess moved up and down.
  auto irradiance = [&](double sign) {
    std::vector<Eigen::Vector3d> rho = recovery.rho;
    for (size_t o : guessed) rho[o] = (rho[o] + sign * out.spread).cwiseMax(0.0).cwiseMin(1.0);
    const ForwardResult r = forward.Render(rho, recovery.Ke);
    std::vector<Eigen::Vector3d> sum(objects, Eigen::Vector3d::Zero());
    const std::vector<int>& object = forward.pixels().object;
    for (size_t i = 0; i < usable.size(); ++i)
      if (usable[i] && object[i] >= 0 && size_t(object[i]) < objects)
        sum[object[i]] += r.pixel_irradiance[i].cast<double>();
    return sum;
  };
  const std::vector<Eigen::Vector3d> up = irradiance(+1), down = irradiance(-1);
  for (size_t o = 0; o < objects; ++o) {
    if (!observed(o)) continue;
    double squares = 0;
    for (int c = 0; c < 3; ++c) {
      const double total = up[o][c] + down[o][c];
      const double r = total > 0 ? std::abs(up[o][c] - down[o][c]) / total : 0.0;
      squares += std::pow(recovery.objects[o].rd[c] * r, 2);
    }
    out.rd_error[o] = std::sqrt(squares / 3.0);
  }
  return out;
}

}  // namespace lumiere
