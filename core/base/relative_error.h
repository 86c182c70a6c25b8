// The spec's error of a prediction over a set of pixels (docs/bundle_format.md,
// materials.json `error`): the relative L1 error
//   sum |measured - predicted| / sum measured,
// accumulated a value (or an RGB triple) at a time.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace lumiere {

struct RelativeL1 {
  double difference = 0, measured = 0;

  // One channel. The difference is taken in the operands' own types (a
  // float photo minus a float synthetic value stays a float difference).
  template <typename M, typename P>
  void Add(M measured_value, P predicted) {
    difference += std::abs(measured_value - predicted);
    measured += measured_value;
  }
  // An RGB triple.
  void Add(const Eigen::Vector3d& measured_value, const Eigen::Vector3d& predicted) {
    difference += (measured_value - predicted).cwiseAbs().sum();
    measured += measured_value.sum();
  }
  // 0 where nothing was measured.
  double Value() const { return measured > 0 ? difference / measured : 0.0; }
};

}  // namespace lumiere
