#include "calib/flat_field.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/base/robust.h"

namespace lumiere {

FlatFieldFit FitFlatField(const std::vector<Image>& uniform,
                          const std::vector<std::vector<uint8_t>>& saturated,
                          const std::vector<Image>& dark) {
  if (uniform.empty()) throw std::invalid_argument("no photo of a uniform surface");
  const int w = uniform[0].width, h = uniform[0].height;
  const size_t n = size_t(w) * h;
  FlatFieldFit out;
  // Black level: the median of the dark frames' mean (robust to hot pixels).
  if (!dark.empty()) {
    std::vector<float> values(n * 3, 0.f);
    for (const Image& d : dark)
      for (size_t i = 0; i < values.size(); ++i) values[i] += d.pixels[i] / float(dark.size());
    out.black_level = Median(&values);
  }
  std::vector<double> mean(n * 3, 0.0);
  std::vector<uint8_t> clipped(n, 0);
  for (size_t k = 0; k < uniform.size(); ++k)
    for (size_t i = 0; i < n; ++i) {
      clipped[i] |= saturated.empty() ? 0 : saturated[k][i];
      for (int c = 0; c < 3; ++c)
        mean[3 * i + c] += (uniform[k].pixels[3 * i + c] - out.black_level) / uniform.size();
    }
  const double cx = (w - 1) / 2.0, cy = (h - 1) / 2.0, half_diagonal = std::hypot(cx, cy);
  auto r2_of = [&](int x, int y) {
    return (std::pow(x - cx, 2) + std::pow(y - cy, 2)) / (half_diagonal * half_diagonal);
  };
  out.flat = Image(w, h, 3);
  double sum2 = 0;
  size_t count = 0;
  for (size_t i = 0; i < n; ++i) out.saturated += clipped[i];
  for (int c = 0; c < 3; ++c) {
    // Least squares on a regular subsample (every second row and column).
    Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Atb = Eigen::Vector4d::Zero();
    for (int y = 0; y < h; y += 2)
      for (int x = 0; x < w; x += 2) {
        const size_t i = size_t(y) * w + x;
        if (clipped[i]) continue;
        const double r2 = r2_of(x, y);
        const Eigen::Vector4d a(1, r2, r2 * r2, r2 * r2 * r2);
        AtA += a * a.transpose();
        Atb += a * mean[3 * i + c];
      }
    const Eigen::Vector4d k = AtA.ldlt().solve(Atb);
    if (!(k[0] > 0)) throw std::runtime_error("the uniform photos are black: no flat field can be fitted");
    out.corner_falloff[c] = (k[0] + k[1] + k[2] + k[3]) / k[0];
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double r2 = r2_of(x, y);
        const double model = k[0] + k[1] * r2 + k[2] * r2 * r2 + k[3] * r2 * r2 * r2;
        const size_t i = size_t(y) * w + x;
        out.flat.pixels[3 * i + c] = float(model / k[0]);
        if (!clipped[i] && model > 0) sum2 += std::pow(mean[3 * i + c] / model - 1, 2), ++count;
      }
  }
  out.fit_rms = count ? std::sqrt(sum2 / count) : 0;
  return out;
}

}  // namespace lumiere
