#include "calib/response_recovery.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace lumiere {

void ResponseRecoveryOptions::Check() const {
  if (bits != 8)
    throw std::invalid_argument(
        "response recovery supports 8-bit codes only (bits = " + std::to_string(bits) + ")");
  if (!(lambda > 0) || !std::isfinite(lambda))
    throw std::invalid_argument("lambda must be a positive number");
  if (samples < 16 || samples > 100000) throw std::invalid_argument("samples must be from 16 to 100000");
  if (black_margin < 0 || saturation_margin < 0 || black_margin + saturation_margin > MaxCode() / 2)
    throw std::invalid_argument(
        "the black and saturation margins must be >= 0 and leave at least half the codes");
}

void Bracket::Check(const ResponseRecoveryOptions& options) const {
  if (exposures.size() < 2) throw std::invalid_argument("a bracket needs at least 2 exposures");
  const size_t n = size_t(width) * height * 3;
  if (width <= 0 || height <= 0) throw std::invalid_argument("the bracket has no pixels");
  for (size_t j = 0; j < exposures.size(); ++j) {
    if (exposures[j].codes.size() != n)
      throw std::invalid_argument("exposure " + std::to_string(j) + " is not width x height x 3 codes");
    if (!(exposures[j].relative_exposure > 0) || !std::isfinite(exposures[j].relative_exposure))
      throw std::invalid_argument("exposure " + std::to_string(j) + " has a non-positive relative exposure");
    for (uint16_t c : exposures[j].codes)
      if (c > options.MaxCode())
        throw std::invalid_argument("exposure " + std::to_string(j) + " has a code above " +
                                    std::to_string(options.MaxCode()));
  }
  bool differ = false;
  for (const Exposure& e : exposures)
    differ |= std::abs(e.relative_exposure / exposures[0].relative_exposure - 1) > 1e-6;
  if (!differ)
    throw std::invalid_argument(
        "all exposures of the bracket are the same: the response cannot be recovered");
}

double HatWeight(int code, int max_code) {
  const double half = 0.5 * max_code;
  return code <= half ? code / half : (max_code - code) / half;
}

double RecoveredResponse::Linear(int code, int channel) const { return std::exp(log_linear[channel][code]); }

nlohmann::json RecoveredResponse::ToResponseFile() const {
  nlohmann::json channels = nlohmann::json::array();
  for (int c = 0; c < 3; ++c) {
    nlohmann::json table = nlohmann::json::array();
    for (double g : log_linear[c]) table.push_back(std::exp(g));
    channels.push_back(table);
  }
  nlohmann::json fit = nlohmann::json::array();
  for (int c = 0; c < 3; ++c)
    fit.push_back({{"rms_stops", rms_stops[c]},
                   {"samples", samples[c]},
                   {"measurements", measurements[c]},
                   {"monotonic_fixes", monotonic_fixes[c]},
                   {"measured_codes", measured_codes[c]}});
  return {{"bits", bits},
          {"channels", channels},
          {"saturation_code", saturation_code},
          {"lumiere",
           {{"method", "Debevec-Malik 1997, hat weights, black and saturated codes masked"},
            {"lambda", lambda},
            {"black_code", black_code},
            {"normalisation", "code " + std::to_string((1 << bits) - 1) + " maps to 1"},
            {"fit", fit}}}};
}

namespace {

// Sample pixels for channel c: half spread uniformly over the range of the
// pixels' summed codes (monotonic in irradiance whatever the response, so
// the samples span it), half at its quantiles (where the picture's pixels
// are). Within each pick, flat pixels (small 3x3 range in the middle
// exposure) are preferred: an edge mixes irradiances. Pixels with fewer than
// two usable codes carry no information about g and are skipped.
std::vector<size_t> SamplePixels(const Bracket& b, int c, const ResponseRecoveryOptions& o) {
  const size_t n = size_t(b.width) * b.height;
  const Exposure& middle = b.exposures[b.exposures.size() / 2];
  struct Candidate {
    int score;
    int roughness;
    size_t pixel;
  };
  std::vector<Candidate> candidates;
  candidates.reserve(n);
  for (int y = 0; y < b.height; ++y)
    for (int x = 0; x < b.width; ++x) {
      const size_t p = size_t(y) * b.width + x;
      int score = 0, usable = 0;
      for (const Exposure& e : b.exposures) {
        // Clamped into the usable range, so that what a masked code reads
        // (a clipped pixel's 253 or 255) cannot change the choice.
        const int z = e.codes[p * 3 + c];
        score += std::clamp(z, o.BlackCode(), o.SaturationCode());
        usable += o.Usable(z);
      }
      if (usable < 2) continue;
      int lo = o.MaxCode(), hi = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = std::clamp(x + dx, 0, b.width - 1), yy = std::clamp(y + dy, 0, b.height - 1);
          const int z = std::clamp(int(middle.codes[(size_t(yy) * b.width + xx) * 3 + c]), o.BlackCode(),
                                   o.SaturationCode());
          lo = std::min(lo, z), hi = std::max(hi, z);
        }
      candidates.push_back({score, hi - lo, p});
    }
  std::vector<size_t> out;
  if (candidates.empty()) return out;
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& l, const Candidate& r) {
    return l.score != r.score ? l.score < r.score : l.pixel < r.pixel;
  });
  std::vector<uint8_t> taken(candidates.size(), 0);
  // The flattest untaken candidate in sorted positions [first, last).
  auto pick = [&](size_t first, size_t last) {
    size_t best = last;
    for (size_t k = first; k < last; ++k)
      if (!taken[k] && (best == last || candidates[k].roughness < candidates[best].roughness)) best = k;
    if (best < last) taken[best] = 1, out.push_back(candidates[best].pixel);
  };
  const size_t m = candidates.size();
  const int bins = o.samples / 2;
  const double lo = candidates.front().score, hi = candidates.back().score;
  for (int k = 0; k < bins; ++k) {
    // Candidates whose score falls in bin k of [lo, hi].
    const double a = lo + (hi - lo) * k / bins, z = lo + (hi - lo) * (k + 1) / bins;
    const auto first = std::lower_bound(candidates.begin(), candidates.end(), a,
                                        [](const Candidate& cd, double v) { return cd.score < v; });
    const auto last = k + 1 == bins
                          ? candidates.end()
                          : std::lower_bound(candidates.begin(), candidates.end(), z,
                                             [](const Candidate& cd, double v) { return cd.score < v; });
    pick(size_t(first - candidates.begin()), size_t(last - candidates.begin()));
  }
  const int quantiles = o.samples - int(out.size());
  for (int k = 0; k < quantiles; ++k)
    pick(m * k / quantiles, std::max(m * (k + 1) / quantiles, m * k / quantiles + 1));
  return out;
}

}  // namespace

RecoveredResponse RecoverResponse(const Bracket& b, const ResponseRecoveryOptions& o) {
  o.Check();
  b.Check(o);
  const int codes = o.MaxCode() + 1;
  RecoveredResponse out;
  out.bits = o.bits;
  out.black_code = o.BlackCode();
  out.saturation_code = o.SaturationCode();
  out.lambda = o.lambda;
  for (int c = 0; c < 3; ++c) {
    const std::vector<size_t> pixels = SamplePixels(b, c, o);
    const int n = int(pixels.size());
    // Unknowns: g(0..max) then ln E_i of the n samples.
    using Triplet = Eigen::Triplet<double>;
    std::vector<Triplet> entries;
    std::vector<double> rhs;
    int row = 0;
    out.measured_codes[c] = {o.MaxCode(), 0};
    for (int i = 0; i < n; ++i)
      for (const Exposure& e : b.exposures) {
        const int z = e.codes[pixels[i] * 3 + c];
        if (!o.Usable(z)) continue;  // black or saturated: not a measurement
        const double w = HatWeight(z, o.MaxCode());
        out.measured_codes[c] = {std::min(out.measured_codes[c][0], z),
                                 std::max(out.measured_codes[c][1], z)};
        entries.emplace_back(row, z, w);
        entries.emplace_back(row, codes + i, -w);
        rhs.push_back(w * std::log(e.relative_exposure));
        ++row;
      }
    const int data_rows = row;
    if (data_rows < codes / 2)
      throw std::invalid_argument("too few usable measurements in channel " + std::to_string(c) + " (" +
                                  std::to_string(data_rows) + "): the bracket is mostly black or saturated");
    // Smoothness (the paper's eq. 3 second term), on every code 1..max-1:
    // g is extrapolated smoothly into the black and saturated codes.
    const double s = o.lambda * std::sqrt(data_rows / double(codes));
    for (int z = 1; z < codes - 1; ++z) {
      const double w = s * HatWeight(z, o.MaxCode());
      entries.emplace_back(row, z - 1, w);
      entries.emplace_back(row, z, -2 * w);
      entries.emplace_back(row, z + 1, w);
      rhs.push_back(0);
      ++row;
    }
    // The gauge: g is known up to a constant; fix g(middle) = 0 (renormalised below).
    entries.emplace_back(row, codes / 2, 1.0);
    rhs.push_back(0);
    ++row;
    Eigen::SparseMatrix<double> A(row, codes + n);
    A.setFromTriplets(entries.begin(), entries.end());
    const Eigen::VectorXd bvec = Eigen::Map<const Eigen::VectorXd>(rhs.data(), row);
    const Eigen::SparseMatrix<double> AtA = A.transpose() * A;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(AtA);
    if (solver.info() != Eigen::Success)
      throw std::runtime_error("response recovery: the least-squares system is singular");
    const Eigen::VectorXd x = solver.solve(A.transpose() * bvec);

    std::vector<double>& g = out.log_linear[c];
    g.assign(x.data(), x.data() + codes);
    // A response table is monotonic (spec): noise can dent g where data is thin.
    for (int z = 1; z < codes; ++z)
      if (g[z] < g[z - 1]) g[z] = g[z - 1], ++out.monotonic_fixes[c];
    const double top = g[codes - 1];
    for (double& v : g) v -= top;

    double sum = 0, weights = 0;
    for (int i = 0; i < n; ++i)
      for (const Exposure& e : b.exposures) {
        const int z = e.codes[pixels[i] * 3 + c];
        if (!o.Usable(z)) continue;
        const double r = x[z] - x[codes + i] - std::log(e.relative_exposure);
        const double w = HatWeight(z, o.MaxCode());
        sum += w * r * r, weights += w;
      }
    out.rms_stops[c] = std::sqrt(sum / std::max(weights, 1e-12)) / std::log(2.0);
    out.samples[c] = n;
    out.measurements[c] = data_rows;
  }
  return out;
}

MergedBracket MergeBracket(const Bracket& b, const RecoveredResponse& r) {
  const int max_code = (1 << r.bits) - 1;
  auto usable = [&](int z) { return z > r.black_code && z < r.saturation_code; };
  std::array<std::vector<double>, 3> linear;
  for (int c = 0; c < 3; ++c)
    for (int z = 0; z <= max_code; ++z) linear[c].push_back(r.Linear(z, c));
  size_t shortest = 0, longest = 0;
  for (size_t j = 0; j < b.exposures.size(); ++j) {
    if (b.exposures[j].relative_exposure < b.exposures[shortest].relative_exposure) shortest = j;
    if (b.exposures[j].relative_exposure > b.exposures[longest].relative_exposure) longest = j;
  }
  MergedBracket out;
  out.radiance = Image(b.width, b.height, 3);
  const size_t n = size_t(b.width) * b.height;
  out.saturated.assign(n, 0);
  out.black.assign(n, 0);
  for (size_t p = 0; p < n; ++p) {
    bool saturated = false, black = false;
    for (int c = 0; c < 3; ++c) {
      double sum = 0, weights = 0;
      bool any_saturated = false;
      for (const Exposure& e : b.exposures) {
        const int z = e.codes[p * 3 + c];
        any_saturated |= z >= r.saturation_code;
        if (!usable(z)) continue;
        const double w = HatWeight(z, max_code);
        sum += w * linear[c][z] / e.relative_exposure;
        weights += w;
      }
      double value;
      if (weights > 0) {
        value = sum / weights;
      } else if (any_saturated) {
        const Exposure& e = b.exposures[shortest];
        value = linear[c][e.codes[p * 3 + c]] / e.relative_exposure;
        saturated = true;
      } else {
        const Exposure& e = b.exposures[longest];
        value = linear[c][e.codes[p * 3 + c]] / e.relative_exposure;
        black = true;
      }
      out.radiance.pixels[p * 3 + c] = float(value);
    }
    out.saturated[p] = saturated;
    out.black[p] = black && !saturated;
    out.saturated_pixels += saturated;
    out.black_pixels += out.black[p];
  }
  return out;
}

}  // namespace lumiere
