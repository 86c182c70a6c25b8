// Robust statistics: the median, and the standard deviation of Gaussian
// noise from the median absolute difference, as the noise checks and the
// ladder's thresholds use them.
#pragma once

#include <algorithm>
#include <vector>

namespace lumiere {

// The median of `v` (its upper median for an even count), reordering it
// partly; 0 when it is empty.
template <typename T>
T Median(std::vector<T>* v) {
  if (v->empty()) return T(0);
  const auto mid = v->begin() + v->size() / 2;
  std::nth_element(v->begin(), mid, v->end());
  return *mid;
}

// The standard deviation of Gaussian noise n from |d| of differences d whose
// noise has standard deviation `scale` x sigma (sqrt 2 for first differences
// n_i - n_j, sqrt 6 for second differences): 1.4826 median |d| / scale, the
// median absolute deviation's consistent estimate, robust to the edges and
// gradients that a few of the differences straddle. 0 when `absolute` is
// empty (reordered partly).
template <typename T>
double MadSigma(std::vector<T>* absolute, double scale) {
  return 1.4826 * Median(absolute) / scale;
}

}  // namespace lumiere
