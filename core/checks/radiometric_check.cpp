#include "core/checks/radiometric_check.h"

#include <algorithm>
#include <cmath>

#include "core/base/robust.h"

namespace lumiere {
namespace {

// A standard normal in expectation: midpoint nodes over [-5, 5] sigma with
// their density as weights (normalised). 81 nodes keep the kinks of clipping
// at 0 and of the dropped saturated codes within 0.1% of the exact mean.
struct NormalNodes {
  std::vector<double> z, w;
  NormalNodes() {
    const int n = 81;
    double total = 0;
    for (int i = 0; i < n; ++i) {
      const double zi = -5.0 + 10.0 * (i + 0.5) / n;
      z.push_back(zi), w.push_back(std::exp(-0.5 * zi * zi)), total += w.back();
    }
    for (double& wi : w) wi /= total;
  }
};

// sigma over horizontal neighbour differences (first differences: MadSigma
// at sqrt 2), robust to edges and to the object's own gradient (as the
// ladder's noise).
double SigmaOf(std::vector<float>& differences) { return MadSigma(&differences, std::sqrt(2.0)); }

// The clean codes of each pixel in a set (set >= 0), estimated as the mean
// of the set's codes (saturated ones included, at their clipped value) over
// a 7 x 7 window: the noise left in it is a seventh, its bias on the mean
// of g a 49th.
std::vector<float> CleanCodes(const Image& values, const std::vector<int>& set) {
  const int w = values.width, h = values.height, r = kCleanWindow;
  std::vector<float> clean(3 * size_t(w) * h, 0.f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      if (set[i] < 0) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      int m = 0;
      for (int yy = std::max(y - r, 0); yy <= std::min(y + r, h - 1); ++yy)
        for (int xx = std::max(x - r, 0); xx <= std::min(x + r, w - 1); ++xx) {
          const size_t j = size_t(yy) * w + xx;
          if (set[j] != set[i]) continue;
          for (int c = 0; c < 3; ++c) mean[c] += values.pixels[3 * j + c];
          ++m;
        }
      for (int c = 0; c < 3; ++c) clean[3 * i + c] = float(mean[c] / m);
    }
  return clean;
}

// Histograms of the clean codes, per set and channel (3 * set + c), of
// `bins` bins over [0, 1]; a set's stays empty when it has no pixel.
std::vector<std::vector<uint32_t>> Histograms(const std::vector<float>& clean, const std::vector<int>& set,
                                              size_t sets, int bins) {
  std::vector<std::vector<uint32_t>> histogram(sets * 3);
  for (size_t i = 0; i < set.size(); ++i)
    if (set[i] >= 0)
      for (int c = 0; c < 3; ++c) {
        std::vector<uint32_t>& hist = histogram[3 * set[i] + c];
        if (hist.empty()) hist.assign(bins, 0);
        ++hist[std::clamp(int(std::lround(clean[3 * i + c] * (bins - 1))), 0, bins - 1)];
      }
  return histogram;
}

}  // namespace

NoiseBias MeasureNoiseBias(const Image& values, const ImageHeader& header, const Response& response,
                           double black_level, const IndexMap& map, const std::vector<uint8_t>& usable,
                           const std::vector<uint8_t>& saturated, size_t objects,
                           const PhotometricReference& paper) {
  NoiseBias out;
  out.bits = header.bits;
  out.objects.resize(objects);
  if (values.channels < 3 || values.width != map.width || values.height != map.height) return out;
  out.measured = !header.is_float;
  const int w = values.width, h = values.height;
  // Each pixel's set: 0..objects-1 the objects, objects + 0 / + 1 the white /
  // black paper cells, -1 none; `kept`: not saturated (what recovery fits).
  const size_t n = size_t(w) * h;
  std::vector<int> set(n, -1);
  for (size_t i = 0; i < n; ++i) {
    const int id = map.ids[i];
    if (usable[i] && id >= 1 && size_t(id) <= objects) set[i] = id - 1;
  }
  if (!paper.pixels.empty()) {
    const double white = *std::max_element(paper.albedo.begin(), paper.albedo.end());
    for (size_t k = 0; k < paper.pixels.size(); ++k)
      set[paper.pixels[k]] = int(objects) + (paper.albedo[k] == white ? 0 : 1);
  }
  auto kept = [&](size_t i) { return set[i] >= 0 && !saturated[i]; };
  const double top = header.bits > 0 && header.bits < 31 ? double((1u << header.bits) - 1) : 65535.0;
  const double half_code = 0.5 / top;
  const size_t sets = objects + 2;
  std::vector<CodeStatistics> stats(sets);
  std::vector<Eigen::Vector3d> sum(sets, Eigen::Vector3d::Zero());
  for (size_t i = 0; i < n; ++i)
    if (kept(i)) {
      ++stats[set[i]].pixels;
      for (int c = 0; c < 3; ++c)
        sum[set[i]][c] += response.ToLinear(values.pixels[3 * i + c], c) - black_level;
    }
  for (size_t s = 0; s < sets; ++s)
    if (stats[s].pixels > 0) stats[s].mean_linear = sum[s] / double(stats[s].pixels);
  if (out.measured) {
    const std::vector<float> clean = CleanCodes(values, set);
    // Horizontal neighbours of one set, per channel: their codes' difference,
    // and the lower and higher of their clean codes. Codes within three sigma
    // of the clip at 0 or of full scale spread less than the noise: sigma from
    // the pairs whose clean codes are clear of both (the first sigma from all
    // pairs). A set with too few such pairs takes the photo's. The pairs are
    // visited again for each margin rather than held (three floats and a set
    // for each of 3 n, the largest buffer of a recovery at 1280 x 960).
    auto for_each_pair = [&](double margin, auto&& take) {
      for (int y = 0; y < h; ++y)
        for (int x = 0; x + 1 < w; ++x) {
          const size_t i = size_t(y) * w + x;
          if (!kept(i) || !kept(i + 1) || set[i + 1] != set[i]) continue;
          for (int c = 0; c < 3; ++c) {
            const float a = clean[3 * i + c], b = clean[3 * (i + 1) + c];
            if (std::min(a, b) > margin && std::max(a, b) < 1.0 - margin)
              take(set[i], std::abs(values.pixels[3 * (i + 1) + c] - values.pixels[3 * i + c]));
          }
        }
    };
    auto sigma_of = [](std::vector<float>& d) { return d.size() >= 3 * kMinNoisePairs ? SigmaOf(d) : -1.0; };
    auto photo_sigma = [&](double margin) {
      std::vector<float> d;
      for_each_pair(margin, [&](int, float di) { d.push_back(di); });
      return sigma_of(d);
    };
    const double first = std::max(photo_sigma(-1.0), 0.0);
    const double clear = photo_sigma(3 * first);
    out.sigma = clear >= 0 ? clear : first;
    std::vector<std::vector<float>> own(sets);
    for_each_pair(3 * out.sigma, [&](int s, float di) { own[s].push_back(di); });
    for (size_t s = 0; s < sets; ++s) {
      const double sigma = sigma_of(own[s]);
      stats[s].sigma = sigma >= 0 ? sigma : out.sigma;
      std::vector<float>().swap(own[s]);
    }
    // Histogram of the clean codes per set and channel, a quarter code a bin.
    const int bins = header.bits > 0 && header.bits <= 10 ? 4 << header.bits : 4096;
    const std::vector<std::vector<uint32_t>> histogram = Histograms(clean, set, sets, bins);
    // Each clean code through the noise: clipped at 0, rounded to a code,
    // dropped at the saturation code. Recovery's rd is the least-squares
    // sum L S / sum S^2 over the kept pixels, S the irradiance, which on one
    // surface goes as the clean value g: so the bias is that of
    // sum g E[kept g'] / sum g^2 E[kept], against 1.
    static const NormalNodes nodes;
    for (size_t s = 0; s < sets; ++s) {
      if (stats[s].pixels == 0) continue;
      for (int c = 0; c < 3; ++c) {
        double noisy = 0, squares = 0, sloped = 0, plain = 0;
        const std::vector<uint32_t>& hist = histogram[3 * s + c];
        for (int b = 0; b < bins; ++b) {
          if (hist[b] == 0) continue;
          const double v = double(b) / (bins - 1), g = response.ToLinear(v, c) - black_level;
          const double dv = 0.5 / top, lo = std::max(v - dv, 0.0), hi = std::min(v + dv, 1.0);
          sloped += hist[b] * std::abs(g) * (response.ToLinear(hi, c) - response.ToLinear(lo, c)) / (hi - lo);
          plain += hist[b] * g * g;
          double seen = 0, retained = 0;
          for (size_t k = 0; k < nodes.z.size(); ++k) {
            const double u = std::clamp(v + stats[s].sigma * nodes.z[k], 0.0, 1.0);
            if (response.Saturated(std::min(u + half_code, 1.0))) continue;
            seen += nodes.w[k] * (response.ToLinear(u, c) - black_level), retained += nodes.w[k];
          }
          noisy += hist[b] * g * seen, squares += hist[b] * g * g * retained;
        }
        if (squares > 0) stats[s].noise_bias[c] = noisy / squares - 1.0;
        if (plain > 0) stats[s].code_slope[c] = sloped / plain;
      }
    }
  }
  for (size_t s = 0; s < objects; ++s) out.objects[s] = stats[s];
  out.white = stats[objects], out.black = stats[objects + 1];
  return out;
}

double NoiseRdError(const CodeStatistics& s, const Eigen::Vector3d& rd) {
  return std::sqrt(rd.cwiseProduct(s.noise_bias).squaredNorm() / 3.0);
}

Eigen::Vector3d CodingCodeBound(const JpegCoding& coding) {
  using Colour = JpegCoding::Colour;
  const Eigen::Vector3d half =
      Eigen::Vector3d(coding.dc_step[0], coding.dc_step[1], coding.dc_step[2]) / 16.0;
  switch (coding.colour) {
    case Colour::kGrey:
      return Eigen::Vector3d::Constant(half[0]);
    case Colour::kRgb:
      return coding.components >= 3 ? half : Eigen::Vector3d::Constant(half[0]);
    case Colour::kYCbCr:
      if (coding.components < 3) return Eigen::Vector3d::Constant(half[0]);
      return {half[0] + 1.402 * half[2], half[0] + 0.344136 * half[1] + 0.714136 * half[2],
              half[0] + 1.772 * half[1]};
    case Colour::kOther:
      break;
  }
  return Eigen::Vector3d::Constant(NAN);
}

double CodingRdError(const CodeStatistics& s, const JpegCoding& coding, const Eigen::Vector3d& rd) {
  const Eigen::Vector3d relative = s.code_slope.cwiseProduct(CodingCodeBound(coding)) / 255.0;
  return std::sqrt(rd.cwiseProduct(relative).squaredNorm() / 3.0);
}

CurveCheck CheckCurve(const PaperCheck& paper, const NoiseBias& noise) {
  CurveCheck out;
  if (!paper.measured || !(paper.ratio > 0)) return out;
  out.measured = true;
  // The paper's scales are least squares over all channels: brighter
  // channels weigh more, so the noise's part is averaged by mean value.
  auto bias = [](const CodeStatistics& s) {
    const double total = s.mean_linear.sum();
    return total > 0 ? s.mean_linear.dot(s.noise_bias) / total : 0.0;
  };
  if (noise.measured && noise.white.pixels > 0 && noise.black.pixels > 0)
    out.noise_ratio = (1.0 + bias(noise.black)) / (1.0 + bias(noise.white));
  // Only what is beyond two standard errors of the ratio is taken as the chain's.
  out.relative_error =
      std::max(0.0, std::abs(paper.ratio / out.noise_ratio - 1.0) - 2.0 * paper.ratio_stderr);
  return out;
}

double CurveRdError(const CurveCheck& curve, const Eigen::Vector3d& rd) {
  return curve.measured ? curve.relative_error * std::sqrt(rd.squaredNorm() / 3.0) : 0.0;
}

}  // namespace lumiere
