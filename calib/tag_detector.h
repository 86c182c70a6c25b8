// AprilTag detection with libapriltag (3.3), corners in OpenCV's pixel
// convention: the library puts (0, 0) at the top-left corner of the first
// pixel; lumiere at its centre, so every coordinate is the library's - 0.5.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "calib/grey_image.h"

namespace lumiere {

struct TagDetectorOptions {
  std::string family = "tag36h11";
  // The library's quad_decimate: detect quads on an image decimated by this
  // factor (1 = full resolution), then refine. The library defaults to 2.
  double decimate = 2.0;
  double blur_sigma = 0.0;   // the library's quad_sigma, pixels
  bool refine_edges = true;  // the library's refine_edges
  double decode_sharpening = 0.25;
  int max_hamming = 2;  // bit errors corrected (the library's default for tag36h11)
  int threads = 1;

  void Check() const;  // throws std::invalid_argument naming the option
};

// The smallest image side tags are looked for in (pixels): a tag36h11 is
// 10 cells across with its white border, and the library needs a few pixels
// a cell; below it (and below half of it once decimated) Detect finds none.
inline constexpr int kMinTagImageSide = 24;

struct TagDetection {
  int id = 0;
  // Corners in the library's order p[0..3] (bottom-left, bottom-right,
  // top-right, top-left of the upright tag), OpenCV pixel convention.
  std::array<Eigen::Vector2d, 4> corners;
  Eigen::Vector2d centre;
  int hamming = 0;    // bits corrected
  double margin = 0;  // decision margin (higher = more confident)
};

// A tag's bitmap as libapriltag draws it (apriltag_to_image): one pixel per
// cell, the whole tag with its white border, row 0 at the top of the upright
// tag; `black_square_cells` is the black square's width in cells.
struct TagBitmap {
  GreyImage cells;
  int black_square_cells = 0;
};
TagBitmap DrawTag(const std::string& family, int id);  // throws std::invalid_argument

class TagDetector {
 public:
  explicit TagDetector(const TagDetectorOptions& options);
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  // Sorted by id, then by the corners (for reproducible output).
  std::vector<TagDetection> Detect(const GreyImage& image) const;

  const TagDetectorOptions& options() const { return options_; }

 private:
  struct Impl;
  TagDetectorOptions options_;
  std::unique_ptr<Impl> impl_;
};

// A detector of these options for a run of detections: its own, or, once
// KeepTagDetectors(true) is called, one kept for the life of the process.
// Building one builds its family's decode table (about 50 ms and tens of MB
// for tag36h11 at two bits corrected), which a process that registers photo
// after photo (the service's recovery worker) pays once, and a command does
// not keep. A kept detector is the lease's alone while it lasts (the
// library's detector is not re-entrant).
class TagDetectorLease {
 public:
  explicit TagDetectorLease(const TagDetectorOptions& options);
  const TagDetector& operator*() const { return *detector_; }
  const TagDetector* operator->() const { return detector_; }

 private:
  std::unique_ptr<TagDetector> own_;
  std::unique_lock<std::mutex> lock_;
  const TagDetector* detector_ = nullptr;
};
void KeepTagDetectors(bool keep);

}  // namespace lumiere
