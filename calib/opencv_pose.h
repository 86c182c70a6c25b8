// OpenCV's pose form (a Rodrigues vector and a translation, as solvePnP and
// calibrateCamera return them) as lumiere's Rigid3d.
#pragma once

#include <opencv2/calib3d.hpp>

#include "core/geometry/rigid3.h"

namespace lumiere {

inline Rigid3d FromRvecTvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Rigid3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.R(r, c) = R.at<double>(r, c);
    out.t[r] = tvec.at<double>(r);
  }
  return out;
}

}  // namespace lumiere
