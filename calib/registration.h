// Model-to-photo registration from AprilTags: the camera pose (and, when
// asked or when camera.json is absent, its intrinsics) that projects the
// tags' declared world corners onto their detected corners.
//
// 1. Detections are matched to tags.json by id; ids not in tags.json are
//    reported, not used.
// 2. Initial poses: each tag alone by IPPE (both of its solutions), and all
//    corners together (SQPnP) when there are two tags or more; each candidate
//    is scored by the median reprojection error over every tag, which resolves
//    the single-tag ambiguity from the other tags.
// 3. Ceres refines the pose over all corners with a Huber loss.
// 4. With three tags or more, each is left out in turn: a tag that the pose of
//    the others predicts worse than outlier_factor x how well that pose fits
//    them (and worse than outlier_floor_px) is rejected, saying why, and the
//    pose is that of the others; only while the others then fit to 0.5 px,
//    and for at most a third of the tags (at least one).
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "calib/tag_detector.h"
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/bundle.h"

namespace lumiere {

// A registration that cannot be done from what the photo shows (exit 1).
class RegistrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Which intrinsics registration refines. One view of a few tags fixes the
// focal length well, but not the principal point and the radial distortion:
// on the diffuse-room fixture (four 30-45 px tags) refining all five moved
// the camera centre by 7 cm and the rotation by 1 degree, refining the focal
// length alone left 7 mm and 0.11 degree with 0.1% focal error
// (docs/registration.md). kFull is for views with many tags.
enum class IntrinsicsRefinement {
  kNone,   // camera.json's intrinsics as they are
  kFocal,  // f (fx, with fy / fx fixed)
  kFull,   // f, cx, cy, k1, k2
};

struct RegistrationOptions {
  IntrinsicsRefinement intrinsics = IntrinsicsRefinement::kNone;
  double huber_px = 1.0;  // robust loss scale, pixels
  // A tag is rejected when the others' pose predicts its corners worse than
  // outlier_factor x the RMS of their own fit, and worse than this floor.
  double outlier_floor_px = 1.5;
  double outlier_factor = 5.0;
  void Check() const;
};

struct TagFit {
  int id = 0;
  bool used = true;
  std::string why;    // when not used
  double rms_px = 0;  // of its four corners under the final pose
  double margin = 0;
  std::array<Eigen::Vector2d, 4> detected;
  std::array<Eigen::Vector2d, 4> projected;
};

struct Registration {
  Rigid3d cam_from_world;
  Camera camera;
  IntrinsicsRefinement intrinsics_refined = IntrinsicsRefinement::kNone;
  double rms_px = 0;  // over the used corners
  // Expected errors of the pose (1 sigma, from the covariance and the
  // corners' noise): camera centre in metres, rotation in degrees.
  double position_sigma_m = 0;
  double rotation_sigma_deg = 0;
  // The same in the image: how far (1 sigma, RMS over the image at the
  // tags' depth) the pose's uncertainty moves the model's projection.
  double image_sigma_px = 0;
  bool reliable = true;  // rms_px <= kReliableRmsPx and image_sigma_px <= kReliableImageSigmaPx
  // The pose's covariance (its six parameters, registration.cpp), from
  // which ProjectionSigmaPx takes any point's; absent where it could not
  // be computed (and for a pose not registered here).
  std::optional<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> pose_covariance;
  std::vector<TagFit> tags;        // every detection, used or not
  std::string initialisation;      // which candidate won ("tag 3 (IPPE)", "all corners (SQPnP)")
  std::vector<std::string> notes;  // anything the user should know (ambiguity, rejections)
};

Registration Register(const std::vector<TagDetection>& detections, const TagSet& tags, const Camera& camera,
                      const RegistrationOptions& options);

// Over this RMS the registration is flagged unreliable: contours would be off
// by more than the usable-pixel mask's thickening covers. 1 px is about three
// times the worst corner noise of the detector on the peer photographs.
inline constexpr double kReliableRmsPx = 1.0;
// A pose whose expected displacement of the model's projection (1 sigma,
// ImageSigmaPx) is over half a pixel is flagged unreliable: the tags cannot
// fix it well enough (too few, too small, too blurred, too grazing) for the
// usable pixels' margin, which allows one pixel of misregistration beyond the
// mixed pixels of a contour (core/checks/usable_mask.h), to hold two sigma of
// it. In pixels, not metres, as what the pose serves is which pixel sees
// which surface: the same pose error is three pixels in a 1280-wide photo and
// one in a 320-wide one (docs/registration.md).
inline constexpr double kReliableImageSigmaPx = 0.5;

// How far (1 sigma, RMS over the points, pixels) the pose's uncertainty
// alone moves the projection of the world points `world`; +inf without a
// covariance or without points.
double ProjectionSigmaPx(const Registration& registration, const std::vector<Eigen::Vector3d>& world);

}  // namespace lumiere
