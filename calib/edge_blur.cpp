#include "calib/edge_blur.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lumiere {
namespace {

// Half the width of the band fitted across an edge: the black border is one
// cell wide inside and the white paper border one cell outside, so the band
// stays within 0.8 cells, and within 3 px (a blur of 1 px spreads over +-3).
constexpr double kMaxHalfWidthPx = 3.0;
constexpr double kCellFraction = 0.8;
constexpr size_t kMinSideSamples = 8;

struct EdgeSamples {
  std::vector<double> d, v;
};

// The integral of the normal CDF: d/dz (z Phi(z) + phi(z)) = Phi(z).
double H(double z) {
  return z * 0.5 * std::erfc(-z / std::sqrt(2.0)) + std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI);
}

// The edge-spread function: the white fraction of a unit pixel whose centre
// is d px outside a step blurred by a Gaussian of `sigma`.
double Spread(double d, double sigma) {
  if (sigma < 1e-3) return std::clamp(d + 0.5, 0.0, 1.0);
  return sigma * (H((d + 0.5) / sigma) - H((d - 0.5) / sigma));
}

// Least squares a, b of v = a + b Spread(d, sigma); returns the residual sum of squares.
double FitLevels(const EdgeSamples& e, double sigma) {
  double n = 0, sp = 0, spp = 0, sv = 0, spv = 0, svv = 0;
  for (size_t k = 0; k < e.d.size(); ++k) {
    const double p = Spread(e.d[k], sigma), v = e.v[k];
    n += 1, sp += p, spp += p * p, sv += v, spv += p * v, svv += v * v;
  }
  const double det = n * spp - sp * sp;
  if (std::abs(det) < 1e-12) return svv - sv * sv / n;
  const double b = (n * spv - sp * sv) / det, a = (sv - b * sp) / n;
  return svv - 2 * a * sv - 2 * b * spv + n * a * a + 2 * a * b * sp + b * b * spp;
}

}  // namespace

std::optional<EdgeBlur> MeasureEdgeBlur(const GreyImage& linear, const TagSet& tags,
                                        const Registration& registration) {
  std::vector<EdgeSamples> edges;
  for (const TagFit& fit : registration.tags) {
    const Tag* tag = tags.Find(fit.id);
    if (!fit.used || !tag) continue;
    std::array<Eigen::Vector2d, 4> px;
    bool seen = true;
    for (int c = 0; c < 4; ++c) {
      const auto p = registration.camera.Project(registration.cam_from_world * tag->corners[c]);
      if (!p)
        seen = false;
      else
        px[c] = *p;
    }
    if (!seen) continue;
    const Eigen::Vector2d centre = (px[0] + px[1] + px[2] + px[3]) / 4;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector2d a = px[c], b = px[(c + 1) % 4];
      const double length = (b - a).norm();
      if (length < 8) continue;
      const Eigen::Vector2d t = (b - a) / length;
      Eigen::Vector2d n(-t.y(), t.x());
      if (n.dot(a - centre) < 0) n = -n;  // outwards: black inside, white outside
      const double half = std::min(kMaxHalfWidthPx, kCellFraction * length / 8);
      EdgeSamples e;
      size_t inside = 0, outside = 0;
      // The band's box, clamped to the picture before any conversion to int
      // (a corner near the camera's plane projects arbitrarily far).
      const Eigen::Vector2d size(linear.width - 1, linear.height - 1);
      const Eigen::Vector2d lo =
          (a.cwiseMin(b).array() - half - 1).matrix().cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(size);
      const Eigen::Vector2d hi =
          (a.cwiseMax(b).array() + half + 1).matrix().cwiseMax(Eigen::Vector2d::Zero()).cwiseMin(size);
      for (int y = int(lo.y()); y <= int(hi.y()); ++y)
        for (int x = int(lo.x()); x <= int(hi.x()); ++x) {
          const Eigen::Vector2d q(x, y);
          const double u = (q - a).dot(t) / length, d = (q - a).dot(n);
          if (u < 0.2 || u > 0.8 || std::abs(d) > half) continue;
          const uint8_t v = linear.at(x, y);
          if (v == 255) continue;  // clipped: not a measurement
          e.d.push_back(d);
          e.v.push_back(v);
          (d < 0 ? inside : outside) += 1;
        }
      if (inside >= kMinSideSamples && outside >= kMinSideSamples) edges.push_back(std::move(e));
    }
  }
  if (edges.empty()) return std::nullopt;
  // sigma by golden-section search on the shared residual (one minimum: the
  // residual falls as the model's spread nears the data's, then rises).
  auto residual = [&](double sigma) {
    double r = 0;
    for (const EdgeSamples& e : edges) r += FitLevels(e, sigma);
    return r;
  };
  double lo = 0.0, hi = 4.0;
  const double g = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo), f1 = residual(x1), f2 = residual(x2);
  while (hi - lo > 1e-3) {
    if (f1 < f2)
      hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo), f1 = residual(x1);
    else
      lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo), f2 = residual(x2);
  }
  EdgeBlur out;
  out.sigma_px = (lo + hi) / 2;
  out.spread_px = std::sqrt(out.sigma_px * out.sigma_px + 1.0 / 12);
  out.edges = edges.size();
  for (const EdgeSamples& e : edges) out.samples += e.d.size();
  return out;
}

}  // namespace lumiere
