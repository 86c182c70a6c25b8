// The camera model: OpenCV's pinhole with the Brown-Conrady distortion
// (k1, k2, p1, p2, k3), in OpenCV's conventions: x right, y down, z forward,
// pixel centres at integer coordinates (docs/bundle_format.md, camera.json).
//
// With normalised coordinates (x, y) = (X/Z, Y/Z) and r^2 = x^2 + y^2:
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy
// (OpenCV, "Camera Calibration and 3D Reconstruction", calib3d module.)
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>

namespace lumiere {

struct Camera {
  int width = 0;                                    // pixels
  int height = 0;                                   // pixels
  double fx = 0, fy = 0;                            // focal lengths, pixels
  double cx = 0, cy = 0;                            // principal point, pixels (centre of pixel (0,0) is 0,0)
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1, k2, p1, p2, k3

  bool HasDistortion() const;

  // Normalised image coordinates -> distorted normalised coordinates.
  Eigen::Vector2d Distort(const Eigen::Vector2d& xy) const;
  // The inverse of Distort, by Newton iterations on the 2x2 Jacobian. Returns
  // nullopt where the iteration does not converge (far outside the
  // calibrated field, where the polynomial folds over).
  std::optional<Eigen::Vector2d> Undistort(const Eigen::Vector2d& xy_distorted) const;

  // A point in the camera frame -> pixel. nullopt for points at or behind the
  // camera plane (z <= 0).
  std::optional<Eigen::Vector2d> Project(const Eigen::Vector3d& p_cam) const;
  // A pixel -> the camera-frame direction (x, y, 1) of the ray through it.
  std::optional<Eigen::Vector3d> Unproject(const Eigen::Vector2d& pixel) const;
  // A distorted pixel -> the pixel an ideal pinhole camera with the same
  // intrinsics would see.
  std::optional<Eigen::Vector2d> UndistortPixel(const Eigen::Vector2d& pixel) const;

  // Horizontal and vertical field of view in degrees (of the pinhole part).
  double FieldOfViewXDegrees() const;
  double FieldOfViewYDegrees() const;
};

// The same camera at `scale` times its resolution: the image plane keeps its
// field of view, so the focal lengths scale with the width and height, and
// the principal point with the pixel grid (pixel centres at integer
// coordinates: the edge of the image, -0.5, stays where it was). The
// distortion is in normalised coordinates and does not change.
Camera ScaledCamera(const Camera& camera, double scale);

}  // namespace lumiere
