#include "calib/registration.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/calib3d.hpp>
#include <optional>
#include <sstream>

#include "calib/opencv_pose.h"
#include "calib/reprojection.h"
#include "core/base/format.h"
#include "core/base/robust.h"

namespace lumiere {
namespace {

// A registration with a larger RMS than this is an error, not a result: ten
// times the 0.3 px goal means the model, the tags or the intrinsics are wrong.
constexpr double kMaxRmsPx = 3.0;
// The detector's corner noise on clean renders of 30-45 px tags (the diffuse
// room: 0.20-0.25 px RMS per tag), the floor of the noise assumed for the
// pose's uncertainty.
constexpr double kCornerNoisePx = 0.2;
// Ten times the goals: a pose the tags cannot fix at all (one or two small
// tags, a blurred photo) is an error, not an unreliable result.
constexpr double kMaxPositionSigmaM = 0.1;
constexpr double kMaxRotationSigmaDeg = 1.0;

struct Observation {
  int id = 0;
  double margin = 0;
  std::array<Eigen::Vector2d, 4> detected;
  std::array<Eigen::Vector3d, 4> world;
};

// Per-corner reprojection errors (pixels) of `obs` under a pose and camera.
std::array<double, 4> CornerErrors(const Observation& obs, const Rigid3d& cam_from_world,
                                   const Camera& camera) {
  std::array<double, 4> e{};
  for (int c = 0; c < 4; ++c) {
    const auto pixel = camera.Project(cam_from_world * obs.world[c]);
    e[c] = pixel ? (*pixel - obs.detected[c]).norm() : 1e6;
  }
  return e;
}

double TagRms(const Observation& obs, const Rigid3d& cam_from_world, const Camera& camera) {
  double sum = 0;
  for (double e : CornerErrors(obs, cam_from_world, camera)) sum += e * e;
  return std::sqrt(sum / 4);
}

double MedianError(const std::vector<Observation>& obs, const Rigid3d& pose, const Camera& camera) {
  std::vector<double> errors;
  for (const Observation& o : obs)
    for (double e : CornerErrors(o, pose, camera)) errors.push_back(e);
  return Median(&errors);
}

cv::Matx33d PinholeMatrix(const Camera& camera) {
  return {camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1};
}

struct Candidate {
  Rigid3d cam_from_world;
  std::string name;
};

// The tag's own frame: origin at corner 0, x along c0->c1, z its normal.
Rigid3d WorldFromTag(const Observation& obs) {
  const Eigen::Vector3d x = (obs.world[1] - obs.world[0]).normalized();
  const Eigen::Vector3d z = x.cross(obs.world[3] - obs.world[0]).normalized();
  Rigid3d world_from_tag;
  world_from_tag.R.col(0) = x;
  world_from_tag.R.col(1) = z.cross(x);
  world_from_tag.R.col(2) = z;
  world_from_tag.t = obs.world[0];
  return world_from_tag;
}

std::vector<Candidate> InitialPoses(const std::vector<Observation>& obs, const Camera& camera) {
  std::vector<Candidate> out;
  const cv::Matx33d K = PinholeMatrix(camera);
  auto undistorted = [&](const Eigen::Vector2d& p) {
    const auto u = camera.UndistortPixel(p);
    return u ? cv::Point2d(u->x(), u->y()) : cv::Point2d(p.x(), p.y());
  };
  for (const Observation& o : obs) {
    const Rigid3d world_from_tag = WorldFromTag(o);
    const Rigid3d tag_from_world = world_from_tag.Inverse();
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector3d p = tag_from_world * o.world[c];
      object.emplace_back(p.x(), p.y(), 0.0);
      image.push_back(undistorted(o.detected[c]));
    }
    std::vector<cv::Mat> rvecs, tvecs;
    try {
      cv::solvePnPGeneric(object, image, K, cv::noArray(), rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
    } catch (const cv::Exception&) {
      continue;  // a degenerate quad: other tags may still do
    }
    for (size_t s = 0; s < rvecs.size(); ++s)
      out.push_back({FromRvecTvec(rvecs[s], tvecs[s]) * tag_from_world,
                     "tag " + std::to_string(o.id) + " (IPPE, solution " + std::to_string(s + 1) + ")"});
  }
  if (obs.size() >= 2) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (const Observation& o : obs)
      for (int c = 0; c < 4; ++c) {
        object.emplace_back(o.world[c].x(), o.world[c].y(), o.world[c].z());
        image.push_back(undistorted(o.detected[c]));
      }
    cv::Mat rvec, tvec;
    try {
      if (cv::solvePnP(object, image, K, cv::noArray(), rvec, tvec, false, cv::SOLVEPNP_SQPNP))
        out.push_back({FromRvecTvec(rvec, tvec), "all corners (SQPnP)"});
    } catch (const cv::Exception&) {
    }
  }
  return out;
}

struct Refined {
  Rigid3d cam_from_world;
  Camera camera;
  std::string report;
};

// A pose as Ceres' parameters: angle-axis, then translation.
void PoseParameters(const Rigid3d& T, double* p) {
  ceres::RotationMatrixToAngleAxis(T.R.data(), p);  // Eigen is column-major, as Ceres expects
  for (int i = 0; i < 3; ++i) p[3 + i] = T.t[i];
}

Rigid3d PoseOf(const double* p) {
  Rigid3d T;
  ceres::AngleAxisToRotationMatrix(p, T.R.data());
  T.t = Eigen::Vector3d(p[3], p[4], p[5]);
  return T;
}

// The registration's least-squares problem over the corners of `obs`: the
// pose block (from `at`) and the intrinsics block K = (fx, cx, cy, k1, k2)
// (from `camera`), K constant, or free in the focal length alone, or free,
// as `intrinsics` says; a Huber loss of `huber_px`.
struct PoseProblem {
  PoseProblem(const std::vector<Observation>& obs, const Rigid3d& at, const Camera& camera,
              IntrinsicsRefinement intrinsics, double huber_px)
      : K{camera.fx, camera.cx, camera.cy, camera.distortion[0], camera.distortion[1]} {
    PoseParameters(at, pose);
    for (const Observation& o : obs)
      for (int c = 0; c < 4; ++c)
        problem.AddResidualBlock(
            ReprojectionResidual::Create(o.world[c], o.detected[c], camera.fy / camera.fx,
                                         camera.distortion[2], camera.distortion[3], camera.distortion[4]),
            new ceres::HuberLoss(huber_px), pose, K);
    if (intrinsics == IntrinsicsRefinement::kNone) problem.SetParameterBlockConstant(K);
    // Focal only: the principal point and k1, k2 stay as given.
    if (intrinsics == IntrinsicsRefinement::kFocal)
      problem.SetManifold(K, new ceres::SubsetManifold(5, {1, 2, 3, 4}));
  }
  double pose[6];
  double K[5];
  ceres::Problem problem;
};

Refined Refine(const std::vector<Observation>& obs, const Rigid3d& initial, const Camera& camera,
               IntrinsicsRefinement intrinsics, double huber_px) {
  PoseProblem fit(obs, initial, camera, intrinsics, huber_px);
  const double* pose = fit.pose;
  const double* K = fit.K;
  const double aspect = camera.fy / camera.fx;
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = 100;
  solver.function_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-12;
  solver.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &fit.problem, &summary);
  if (intrinsics != IntrinsicsRefinement::kNone) {
    ceres::Covariance::Options covariance_options;
    covariance_options.algorithm_type = ceres::DENSE_SVD;
    covariance_options.null_space_rank = -1;
    covariance_options.min_reciprocal_condition_number = 1e-14;
    ceres::Covariance covariance(covariance_options);
    std::vector<std::pair<const double*, const double*>> blocks = {{K, K}};
    if (!covariance.Compute(blocks, &fit.problem))
      throw RegistrationError(
          "the tags cannot fix the camera's intrinsics from this view (the problem is rank-deficient): give "
          "camera.json, or show tags on two planes or more");
  }
  Refined out;
  out.cam_from_world = PoseOf(pose);
  out.camera = camera;
  out.camera.fx = K[0];
  out.camera.fy = K[0] * aspect;
  out.camera.cx = K[1];
  out.camera.cy = K[2];
  out.camera.distortion[0] = K[3];
  out.camera.distortion[1] = K[4];
  out.report = summary.BriefReport();
  return out;
}

// " 1 2 5": the ids of the tags used, for messages.
std::string IdList(const std::vector<Observation>& obs) {
  std::string ids;
  for (const Observation& o : obs) ids += " " + std::to_string(o.id);
  return ids;
}

// The covariance of the pose (angle-axis, translation) at `at`, for corners
// of noise `sigma_px`: Ceres' covariance of the pose block at the solution,
// with the intrinsics free where they were refined. Nullopt when the tags do
// not fix the pose (rank-deficient).
using PoseCov = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;
std::optional<PoseCov> PoseCovariance(const std::vector<Observation>& obs, const Rigid3d& at,
                                      const Camera& camera, IntrinsicsRefinement intrinsics, double huber_px,
                                      double sigma_px) {
  PoseProblem fit(obs, at, camera, intrinsics, huber_px);
  const double* pose = fit.pose;
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  options.null_space_rank = -1;
  ceres::Covariance covariance(options);
  if (!covariance.Compute(std::vector<std::pair<const double*, const double*>>{{pose, pose}}, &fit.problem))
    return std::nullopt;
  PoseCov cov;
  covariance.GetCovarianceBlock(pose, pose, cov.data());
  return PoseCov(cov * (sigma_px * sigma_px));
}

// d f(pose) / d pose by central differences, for f: 6 parameters -> N values.
template <int N, typename F>
Eigen::Matrix<double, N, 6> NumericJacobian(const Rigid3d& at, const F& f) {
  double pose[6];
  PoseParameters(at, pose);
  Eigen::Matrix<double, N, 6> J;
  const double eps = 1e-7;
  for (int i = 0; i < 6; ++i) {
    double plus[6], minus[6];
    std::copy(pose, pose + 6, plus);
    std::copy(pose, pose + 6, minus);
    plus[i] += eps;
    minus[i] -= eps;
    J.col(i) = (f(plus) - f(minus)) / (2 * eps);
  }
  return J;
}

// The pose's expected errors: the root of the trace of the covariance of the
// camera centre (metres) and of the rotation error vector (degrees).
std::pair<double, double> PoseUncertainty(const Rigid3d& at, const PoseCov& cov) {
  const auto Jc = NumericJacobian<3>(
      at, [](const double* p) { return Eigen::Vector3d(PoseOf(p).SourceOriginInTarget()); });
  const auto Jr = NumericJacobian<3>(at, [&](const double* p) {
    const Eigen::Matrix3d delta = at.R.transpose() * PoseOf(p).R;
    Eigen::Vector3d v;
    ceres::RotationMatrixToAngleAxis(delta.data(), v.data());
    return v;
  });
  return {std::sqrt((Jc * cov * Jc.transpose()).trace()),
          std::sqrt((Jr * cov * Jr.transpose()).trace()) * 180 / M_PI};
}

// How far (RMS over the points, pixels) the pose's uncertainty alone may
// move the projection of the world points `world`.
double ProjectionSigmaPx(const std::vector<Eigen::Vector3d>& world, const Rigid3d& at, const Camera& camera,
                         const PoseCov& cov) {
  if (world.empty()) return INFINITY;
  double sum = 0;
  for (const Eigen::Vector3d& w : world) {
    const auto J = NumericJacobian<2>(at, [&](const double* p) {
      const auto px = camera.Project(PoseOf(p) * w);
      return px ? Eigen::Vector2d(*px) : Eigen::Vector2d::Zero().eval();
    });
    sum += (J * cov * J.transpose()).trace();
  }
  return std::sqrt(sum / double(world.size()));
}

// The same over a tag's corners: what a prediction of it can be trusted to.
double PredictionSigmaPx(const Observation& o, const Rigid3d& at, const Camera& camera, const PoseCov& cov) {
  return ProjectionSigmaPx({o.world.begin(), o.world.end()}, at, camera, cov);
}

// How far (RMS over the image, pixels) the pose's uncertainty alone may move
// the projection of what the photo shows: the rays through a 9 x 9 grid of
// the image (its pixel centres at 5% to 95% of each side), each at the median
// depth of the used tags' corners, projected under the perturbed pose. The
// displacements near the tags are small, those far from them large (a
// rotation and a translation that the tags cannot tell apart cancel at their
// depth only); the RMS over the grid is what a usable-pixel margin has to hold.
double ImageSigmaPx(const std::vector<Observation>& used, const Rigid3d& at, const Camera& camera,
                    const PoseCov& cov) {
  std::vector<double> depths;
  for (const Observation& o : used)
    for (const Eigen::Vector3d& w : o.world) depths.push_back((at * w).z());
  if (depths.empty()) return INFINITY;
  std::nth_element(depths.begin(), depths.begin() + depths.size() / 2, depths.end());
  const double depth = depths[depths.size() / 2];
  constexpr int kGrid = 9;
  std::vector<Eigen::Vector3d> points;  // world
  const Rigid3d world_from_cam = at.Inverse();
  for (int gy = 0; gy < kGrid; ++gy)
    for (int gx = 0; gx < kGrid; ++gx) {
      const Eigen::Vector2d pixel((0.05 + 0.9 * gx / (kGrid - 1)) * camera.width,
                                  (0.05 + 0.9 * gy / (kGrid - 1)) * camera.height);
      const auto ray = camera.Unproject(pixel);
      if (ray && ray->z() > 1e-6)
        points.push_back(world_from_cam * Eigen::Vector3d(*ray * (depth / ray->z())));
    }
  return ProjectionSigmaPx(points, at, camera, cov);
}

}  // namespace

double ProjectionSigmaPx(const Registration& registration, const std::vector<Eigen::Vector3d>& world) {
  if (!registration.pose_covariance) return INFINITY;
  return ProjectionSigmaPx(world, registration.cam_from_world, registration.camera,
                           *registration.pose_covariance);
}

void RegistrationOptions::Check() const {
  if (!(huber_px > 0)) throw std::invalid_argument("the Huber scale must be positive (pixels)");
  if (!(outlier_floor_px > 0)) throw std::invalid_argument("the outlier floor must be positive (pixels)");
  if (!(outlier_factor > 1)) throw std::invalid_argument("the outlier factor must be over 1");
}

namespace {

// The detections of declared tags, the most confident of each id, as
// observations; every detection goes into out->tags, with why it is not
// used where it is not.
std::vector<Observation> Observations(const std::vector<TagDetection>& detections, const TagSet& tags,
                                      Registration* out) {
  std::vector<Observation> obs;
  std::map<int, const TagDetection*> best;  // the most confident detection of each id
  for (const TagDetection& d : detections) {
    if (!tags.Find(d.id)) continue;
    auto [it, inserted] = best.emplace(d.id, &d);
    if (!inserted && d.margin > it->second->margin) it->second = &d;
  }
  std::string seen;
  for (const TagDetection& d : detections) {
    seen += (seen.empty() ? "" : ", ") + std::to_string(d.id);
    TagFit fit;
    fit.id = d.id;
    fit.margin = d.margin;
    fit.detected = d.corners;
    if (!tags.Find(d.id)) {
      fit.used = false;
      fit.why = "not in tags.json";
    } else if (best[d.id] != &d) {
      fit.used = false;
      fit.why = "id detected twice; the detection with the larger margin is used";
    } else {
      Observation o;
      o.id = d.id;
      o.margin = d.margin;
      o.detected = d.corners;
      o.world = tags.Find(d.id)->corners;
      obs.push_back(o);
    }
    out->tags.push_back(fit);
  }
  if (obs.empty())
    throw RegistrationError(detections.empty()
                                ? "no AprilTag of family " + tags.family + " was detected in the photo"
                                : "none of the detected tags (ids " + seen + ") is in tags.json");

  return obs;
}

// The initial pose: every candidate (InitialPoses) with each focal length
// to try, the one of least median reprojection error.
std::pair<Candidate, Camera> InitialPose(const std::vector<Observation>& obs, const Camera& camera,
                                         const RegistrationOptions& options) {
  std::vector<Camera> cameras = {camera};
  if (options.intrinsics != IntrinsicsRefinement::kNone) {
    for (double hfov = 30; hfov <= 120; hfov += 10) {
      Camera c = camera;
      c.fx = (camera.width / 2.0) / std::tan(hfov * M_PI / 360);
      c.fy = c.fx * camera.fy / camera.fx;
      cameras.push_back(c);
    }
  }
  double best_score = 1e300;
  Candidate chosen;
  Camera chosen_camera = camera;
  for (const Camera& c : cameras) {
    for (const Candidate& candidate : InitialPoses(obs, c)) {
      const double score = MedianError(obs, candidate.cam_from_world, c);
      if (score < best_score) best_score = score, chosen = candidate, chosen_camera = c;
    }
  }
  if (best_score > 1e5) throw RegistrationError("no initial pose puts the tags in front of the camera");
  return {chosen, chosen_camera};
}

// Refines the pose; then, while three tags or more remain, leaves each out
// in turn: a tag that the others' pose predicts badly, against how well
// that pose fits the others, was moved (or misdeclared). Rejects the worst,
// repeats.
// Two guards keep a wrong model or wrong intrinsics (which make every tag
// disagree) from being explained away as moved tags: the others must then
// fit to half the reliable RMS (detector noise, not a bias), and at most a
// third of the tags (at least one) may be rejected.
// Returns the observations kept, with their fit in *refined.
std::vector<Observation> RefineAndReject(const std::vector<Observation>& obs, const Candidate& chosen,
                                         const Camera& chosen_camera, const RegistrationOptions& options,
                                         Refined* refined_out, Registration* out) {
  std::vector<Observation> used = obs;
  Refined refined = Refine(used, chosen.cam_from_world, chosen_camera, options.intrinsics, options.huber_px);
  const size_t max_rejections = std::max<size_t>(1, obs.size() / 3);
  while (used.size() >= 3 && obs.size() - used.size() < max_rejections) {
    size_t worst = 0;
    double worst_ratio = 0, worst_prediction = 0, worst_others = 0;
    Refined worst_fit;
    for (size_t i = 0; i < used.size(); ++i) {
      std::vector<Observation> rest = used;
      rest.erase(rest.begin() + i);
      const Refined fit =
          Refine(rest, refined.cam_from_world, refined.camera, options.intrinsics, options.huber_px);
      const double prediction = TagRms(used[i], fit.cam_from_world, fit.camera);
      double sum = 0;
      for (const Observation& o : rest) sum += std::pow(TagRms(o, fit.cam_from_world, fit.camera), 2);
      const double others = std::sqrt(sum / rest.size());
      // The disagreement counts against what the others' fit leaves and what
      // their pose's uncertainty allows at this tag (two tags on one wall
      // predict a third on another poorly: that is no sign it moved).
      const auto cov = PoseCovariance(rest, fit.cam_from_world, fit.camera, options.intrinsics,
                                      options.huber_px, std::max(others, kCornerNoisePx));
      const double allowed =
          cov ? PredictionSigmaPx(used[i], fit.cam_from_world, fit.camera, *cov) : INFINITY;
      const double ratio = prediction / std::max(std::hypot(others, allowed), 1e-9);
      if (prediction > options.outlier_floor_px && others <= kReliableRmsPx / 2 && ratio > worst_ratio)
        worst = i, worst_ratio = ratio, worst_prediction = prediction, worst_others = others, worst_fit = fit;
    }
    if (worst_ratio <= options.outlier_factor) break;
    for (TagFit& fit : out->tags)
      if (fit.id == used[worst].id && fit.used) {
        fit.used = false;
        fit.why = "its corners disagree with the other tags: the pose they give puts it " +
                  Fixed(worst_prediction, 2) + " px (RMS) from where it was detected, while they fit to " +
                  Fixed(worst_others, 2) + " px; it was probably moved from its declared place";
        out->notes.push_back("tag " + std::to_string(fit.id) + " rejected: " + fit.why);
      }
    used.erase(used.begin() + worst);
    refined = worst_fit;
  }
  *refined_out = refined;
  return used;
}

// Every tag's projected corners and RMS error at the final pose; the RMS
// over the used tags' corners (out->rms_px). Returns the used corners' count.
int TagResiduals(const std::vector<TagDetection>& detections, const TagSet& tags, Registration* out) {
  double sum = 0;
  int count = 0;
  for (TagFit& fit : out->tags) {
    const TagDetection* d = nullptr;
    for (const TagDetection& candidate : detections)
      if (candidate.id == fit.id && candidate.corners[0] == fit.detected[0]) d = &candidate;
    const Tag* tag = tags.Find(fit.id);
    if (!tag || !d) continue;
    Observation o;
    o.world = tag->corners;
    o.detected = fit.detected;
    const auto errors = CornerErrors(o, out->cam_from_world, out->camera);
    double tag_sum = 0;
    for (int c = 0; c < 4; ++c) {
      const auto p = out->camera.Project(out->cam_from_world * tag->corners[c]);
      fit.projected[c] = p ? *p : Eigen::Vector2d(NAN, NAN);
      tag_sum += errors[c] * errors[c];
    }
    fit.rms_px = std::sqrt(tag_sum / 4);
    if (fit.used) sum += tag_sum, count += 4;
  }
  out->rms_px = std::sqrt(sum / count);
  return count;
}

// The pose's uncertainty from the used tags, and the verdicts on it: an
// error when it cannot be used, unreliable when it is poor.
void PoseVerdict(const std::vector<Observation>& used, const RegistrationOptions& options,
                 Registration* out) {
  // The corners' noise: what the fit left, but never less than the
  // detector's own on clean renders (with few corners the residual says
  // little: one tag leaves 2 degrees of freedom).
  const double sigma_px = std::max(out->rms_px, kCornerNoisePx);
  const auto cov =
      PoseCovariance(used, out->cam_from_world, out->camera, options.intrinsics, options.huber_px, sigma_px);
  const auto uncertainty =
      cov ? PoseUncertainty(out->cam_from_world, *cov) : std::make_pair(double(INFINITY), double(INFINITY));
  out->position_sigma_m = uncertainty.first;
  out->rotation_sigma_deg = uncertainty.second;
  out->image_sigma_px = cov ? ImageSigmaPx(used, out->cam_from_world, out->camera, *cov) : double(INFINITY);
  if (cov) out->pose_covariance = *cov;
  out->reliable = out->rms_px <= kReliableRmsPx;
  if (!out->reliable)
    out->notes.push_back("reprojection RMS " + Fixed(out->rms_px, 2) + " px is over " +
                         Fixed(kReliableRmsPx, 1) +
                         " px: the registration, and what is measured with it, is unreliable");
  // (Not when the full intrinsics were asked for from one view: then the
  // pose is as poorly fixed as the principal point, which the user chose.)
  if (options.intrinsics != IntrinsicsRefinement::kFull &&
      (out->position_sigma_m > kMaxPositionSigmaM || out->rotation_sigma_deg > kMaxRotationSigmaDeg))
    throw RegistrationError(
        "the tags cannot fix the pose: from " + std::to_string(used.size()) + " tag(s) (ids" + IdList(used) +
        ") its expected error is " + Fixed(out->position_sigma_m * 1000, 0) + " mm and " +
        Fixed(out->rotation_sigma_deg, 2) + " degrees (at most " + Fixed(kMaxPositionSigmaM * 1000, 0) +
        " mm and " + Fixed(kMaxRotationSigmaDeg, 1) + " can be used): show more tags, larger or sharper");
  if (!(out->image_sigma_px <= kReliableImageSigmaPx)) {
    out->reliable = false;
    out->notes.push_back("the tags fix the pose poorly: its expected error moves the model's projection by " +
                         Fixed(out->image_sigma_px, 2) + " px (over " + Fixed(kReliableImageSigmaPx, 1) +
                         " px; " + Fixed(out->position_sigma_m * 1000, 0) + " mm and " +
                         Fixed(out->rotation_sigma_deg, 2) + " degrees), from " +
                         std::to_string(used.size()) + " tag(s) at " + Fixed(sigma_px, 2) +
                         " px corner noise: the registration, and what is measured with it, is unreliable");
  }
}

}  // namespace

Registration Register(const std::vector<TagDetection>& detections, const TagSet& tags, const Camera& camera,
                      const RegistrationOptions& options) {
  options.Check();
  Registration out;
  const std::vector<Observation> obs = Observations(detections, tags, &out);
  const auto [chosen, chosen_camera] = InitialPose(obs, camera, options);
  out.initialisation = chosen.name;
  if (obs.size() == 1)
    out.notes.push_back(
        "one tag only: its pose ambiguity (IPPE's two solutions) is resolved by reprojection alone");
  Refined refined;
  const std::vector<Observation> used = RefineAndReject(obs, chosen, chosen_camera, options, &refined, &out);
  out.cam_from_world = refined.cam_from_world;
  out.camera = refined.camera;
  out.intrinsics_refined = options.intrinsics;
  const int count = TagResiduals(detections, tags, &out);
  if (out.rms_px > kMaxRmsPx)
    throw RegistrationError(
        "the tags do not fit the model: reprojection RMS " + Fixed(out.rms_px, 2) + " px over " +
        std::to_string(count / 4) +
        " tag(s) (at most 3 px is plausible): check tags.json, camera.json and the model's units");
  PoseVerdict(used, options, &out);
  return out;
}

}  // namespace lumiere
