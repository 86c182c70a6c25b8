#include "calib/overlay.h"

#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "calib/register_bundle.h"

namespace lumiere {

Image DrawRegistrationOverlay(const GreyImage& photo, const BundleRegistration& r) {
  const IndexMap& map = r.index_map;
  // The photo, dimmed so the drawing stands out.
  cv::Mat canvas(photo.height, photo.width, CV_8UC3);
  for (int y = 0; y < photo.height; ++y)
    for (int x = 0; x < photo.width; ++x) {
      const uint8_t v = uint8_t(photo.at(x, y) * 0.7);
      canvas.at<cv::Vec3b>(y, x) = {v, v, v};
    }
  // Model edges: pixels whose right or lower neighbour sees another surface.
  for (int y = 0; y < map.height && y < photo.height; ++y)
    for (int x = 0; x < map.width && x < photo.width; ++x) {
      const uint16_t id = map.at(x, y);
      if ((x + 1 < map.width && map.at(x + 1, y) != id) || (y + 1 < map.height && map.at(x, y + 1) != id))
        canvas.at<cv::Vec3b>(y, x) = {255, 220, 0};  // BGR: cyan
    }
  // Tags: projected corners (green circles), detected (red crosses), id and RMS.
  const int shift = 4;  // sub-pixel drawing, 1/16 px
  auto point = [&](const Eigen::Vector2d& p) {
    return cv::Point(int(std::lround(p.x() * 16)), int(std::lround(p.y() * 16)));
  };
  for (const TagFit& t : r.registration.tags) {
    const cv::Scalar detected = t.used ? cv::Scalar(60, 60, 255) : cv::Scalar(0, 140, 255);
    for (int c = 0; c < 4; ++c) {
      if (std::isfinite(t.projected[c].x()))
        cv::circle(canvas, point(t.projected[c]), 4 * 16, {80, 255, 80}, 1, cv::LINE_AA, shift);
      const Eigen::Vector2d d = t.detected[c];
      cv::line(canvas, point(d + Eigen::Vector2d(-3, -3)), point(d + Eigen::Vector2d(3, 3)), detected, 1,
               cv::LINE_AA, shift);
      cv::line(canvas, point(d + Eigen::Vector2d(-3, 3)), point(d + Eigen::Vector2d(3, -3)), detected, 1,
               cv::LINE_AA, shift);
    }
    char label[64];
    std::snprintf(label, sizeof label, "%d: %.2f px%s", t.id, t.rms_px, t.used ? "" : " (rejected)");
    const Eigen::Vector2d anchor = t.detected[3] + Eigen::Vector2d(0, -6);
    cv::putText(canvas, label, cv::Point(int(anchor.x()), int(anchor.y())), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                detected, 1, cv::LINE_AA);
  }
  char summary[128];
  std::snprintf(summary, sizeof summary, "RMS %.3f px, %zu tag(s)", r.registration.rms_px,
                r.registration.tags.size());
  cv::putText(canvas, summary, {8, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1, cv::LINE_AA);
  Image out(canvas.cols, canvas.rows, 3);
  for (int y = 0; y < canvas.rows; ++y)
    for (int x = 0; x < canvas.cols; ++x) {
      const cv::Vec3b bgr = canvas.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) out.at(x, y, c) = bgr[2 - c] / 255.0f;
    }
  return out;
}

}  // namespace lumiere
