// Reflectance recovery, first rung of the hypothesis ladder
// (docs/method.md): every object perfectly diffuse.
//
// The loop of the reference method: synthesise with global illumination,
// compare with the photo on each object's usable pixels, correct. Here the
// correction is the least-squares reflectance of each object for the
// irradiance of the current solution,
//   rd_o = sum_p L_p S_p / sum_p S_p^2,  S_p = H_p / pi  (per channel),
// which converges in a few solves (the reference stops after about four)
// because only the indirect part of H depends on the reflectances.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "core/inverse/specular.h"
#include "core/io/image.h"
#include "core/render/forward.h"

namespace lumiere {

// How RecoverDiffuse corrects the reflectances from the second pass on
// (docs/ladder.md, "Diffuse recovery", compares them).
//  - kIterate: each observed object's rd set to its own least-squares value
//    for the current irradiance (the reference's iterative correction), one
//    radiosity solve per pass.
//  - kJoint: Newton on all those least-squares conditions at once
//    (sum_p (L_p - rd_o S_p) S_p = 0 for every observed object o and
//    channel, with the photometric scale, and the unobserved objects' shared
//    rd fitted to the paper or held at the observed objects' mean), whose
//    Jacobian takes the irradiance's derivatives by every rd from the radiosity system
//    (ForwardModel::Derivatives): one solve for the pass and one right-hand
//    side per unknown. The same fixed point, reached in fewer passes.
enum class DiffuseSolver { kIterate, kJoint };

// Pixel i (row-major) of a 3-channel image.
inline Eigen::Vector3d PixelRgb(const Image& image, size_t i) {
  return {image.pixels[3 * i], image.pixels[3 * i + 1], image.pixels[3 * i + 2]};
}

struct DiffuseRecoveryOptions {
  int max_iterations = 20;
  double tolerance = 1e-4;  // stop when no rd moves by more than this
  DiffuseSolver solver = DiffuseSolver::kJoint;
  // kJoint: the derivative solves' Gauss-Seidel tolerance (relative, as
  // RadiosityOptions::tolerance): Newton needs its Jacobian only roughly (an
  // error e in it slows it to linear convergence at a rate about e).
  double derivative_tolerance = 1e-4;
  // Fewer usable pixels than this (an 8 x 8 patch) and an object is
  // `unobserved`: it still takes part in the illumination, with the
  // area-weighted mean rd of the observed objects (kJoint: at the solution,
  // one more condition of its Newton step; kIterate: after the first pass);
  // or, with the exposure known and a paper of known albedo seen, with one
  // reflectance (per channel) shared by the unobserved objects, fitted so
  // that the paper's predicted radiance matches the photo (RecoverDiffuse).
  size_t min_pixels = 64;
  // The most rd error allowed on the tags' black paper (PaperCheck): issue
  // 6's goal for a diffuse rd. Over it, nothing in the photo is reliable.
  double max_paper_error = 0.02;
  void Check() const;
};

// An object's part in a diffuse recovery.
enum class ObjectRole {
  kDiffuse,     // its rd is fitted to its pixels
  kEmitter,     // a light source: its Ke is known or fitted, its rd not
  kUnobserved,  // too few usable pixels: its rd is estimated (DiffuseRecoveryOptions::min_pixels)
  kHeld,        // held at a reflectance (DiffuseConstraints::held): a confirmed specular object
};

struct ObjectFit {
  ObjectRole role = ObjectRole::kDiffuse;
  size_t pixels = 0;                 // usable pixels used
  size_t pixels_through_mirror = 0;  // observations through confirmed mirrors
  Eigen::Vector3d rd = Eigen::Vector3d::Constant(0.5);
  Eigen::Vector3d rd_stderr = Eigen::Vector3d::Zero();
  Eigen::Vector3d Ke = Eigen::Vector3d::Zero();  // emitters
  double error = 0;                              // the spec's relative L1 error on its usable pixels
  // Seen only through mirrors: how far its rd may be off through what the
  // mirrors' fits leave unexplained (rd, RMS over channels, x the mean of
  // ThroughError over its observations; docs/ladder.md).
  double through_mirror_rd_error = 0;
  bool reliable = true;
  std::string why;  // when not reliable, or how Ke was found
};

// Pixels of known radiance that fix the photometric scale when frames.json
// gives no exposure_scale: the tags' paper (docs/bundle_format.md,
// paper_albedo), or a visible emitter of known Ke. Per reference pixel: its
// index, its albedo, what it emits (zero for paper), its tag (or
// kEmitterReference). Predicted radiance: albedo x irradiance / pi + emission.
inline constexpr int kEmitterReference = -2;
struct PhotometricReference {
  std::vector<size_t> pixels;
  std::vector<double> albedo;
  std::vector<int> tag;
  std::vector<Eigen::Vector3d> emission;  // empty: none emits
  std::string source;  // for the output: "the tags' paper (paper_albedo)", "emitter lamp (Ke)"
};

// What the ladder (core/inverse/ladder.h) fixes for a further diffuse pass: objects
// held at a reflectance (confirmed specular: they are not refitted), and
// objects seen through confirmed mirrors. Entry k of `mirror_view` is image
// pixel mirror_view->pixels[k], whose radiance is rd_m S + rs_m L(hit) for
// the mirror's rd_m, rs_m: so L(hit) = (L - rd_m S) / rs_m observes the
// object hit, with the irradiance at the hit.
struct DiffuseConstraints {
  std::vector<std::optional<Eigen::Vector3d>> held;  // per object; empty: none held
  const SpecularView* mirror_view = nullptr;
  std::vector<size_t> mirror_entries;                 // the entries used
  std::vector<Eigen::Vector3d> mirror_rd, mirror_rs;  // per used entry: its mirror's
  std::vector<double> mirror_error;  // per used entry: its mirror rung's relative error beyond the noise
  // The emitters' light the confirmed mirrors reflect onto the elements, with
  // each mirror's rs (in light->mirrors order).
  const MirrorLight* light = nullptr;
  std::vector<Eigen::Vector3d> light_rs;
};

struct DiffuseRecovery {
  std::vector<ObjectFit> objects;
  std::vector<Eigen::Vector3d> rho;  // the reflectances used in the final render
  std::vector<Eigen::Vector3d> Ke;
  int iterations = 0;
  // Radiosity solves: renders (the final one and the paper's probes
  // included), and kJoint's derivative right-hand sides with their
  // Gauss-Seidel sweeps (each sweep over all of them at once).
  int solves = 0;
  int derivative_solves = 0, derivative_sweeps = 0;
  // kJoint: passes whose Newton system had no solution, which took the
  // iteration's update instead.
  int joint_fallbacks = 0;
  std::vector<double> error_per_iteration;  // all observed pixels, the spec's error
  // [iteration][object]: each fitted object's error on its own pixels in
  // that pass (-1 for objects not fitted).
  std::vector<std::vector<double>> object_error_per_iteration;
  ForwardResult final;
  // With a photometric reference: the exposure scale found (linear value per
  // unit radiance), each tag's own, and the radiance image it gives.
  double scale = 1.0;
  std::vector<std::pair<int, double>> scale_per_tag;
  Image radiance;
  // The tags' paper fitted the unobserved objects' shared rd, and the fit
  // stopped at a bound of its range (0, or kPaperFitRdBound, in a channel):
  // the paper asks for light the model cannot give, so the fit is no
  // measurement of their light.
  bool unobserved_fit_at_bound = false;
};

// The upper bound of the unobserved objects' shared rd fitted to the paper
// (the paper could ask for more light than any wall gives).
inline constexpr double kPaperFitRdBound = 0.95;

// `photo`: the photo in radiance (unit of Ke), or, with a `reference`, in
// linear values of unknown scale: the scale is then fitted in each pass as
//   s = sum_p v_p a_p S_p / sum_p (a_p S_p)^2  over the reference pixels
// (all channels), and the radiance is photo / s. `usable`: per pixel (the
// usable-pixel mask with saturated pixels already removed).
//
// `paper`: with the exposure known (no `reference`), the tags' paper of
// known albedo. The light the unobserved objects reflect reaches the paper
// too, so the paper's brightness fixes their reflectance: from the second
// pass on, their shared rd is moved per channel by a Newton step (its
// derivative by a finite difference, one extra render) towards the paper's
// least-squares scale photo / predicted = 1. Where that derivative is under
// kPaperSensitivity (the unobserved objects' light hardly reaches the
// paper) they keep the mean default. The paper's scale is then no longer a
// check of the exposure: the forward model's bias the ladder measures on it
// (core/inverse/ladder.h) is after its own scale in any case.
// kJoint: the derivatives are computed again only after a step that moved
// some rd by more than this (measured: docs/ladder.md, "Diffuse recovery").
inline constexpr double kJointRefresh = 0.01;
inline constexpr double kPaperSensitivity = 0.05;  // d(paper scale) / d(rd): rd 0.1 moves the paper by 0.5 %
DiffuseRecovery RecoverDiffuse(const ForwardModel& forward, const Image& photo,
                               const std::vector<uint8_t>& usable, const DiffuseRecoveryOptions& options,
                               const PhotometricReference* reference = nullptr, const Progress& progress = {},
                               const DiffuseConstraints* constraints = nullptr,
                               const PhotometricReference* paper = nullptr);

// The tags' paper as a test of the whole radiometric chain (response curve,
// registration, blur, noise, compression) on this photo. Its white and black
// cells have known albedos (paper_albedo) and, side by side on one tag, the
// same irradiance, so the forward model's own errors cancel between them:
// with a right chain, photo / (albedo x S) is the same on both. A wrong
// response curve, a pose a pixel off (cells mixed) or a spoiled image makes
// them differ. `ratio` = black scale / white scale (least squares over each
// kind of cell, all channels): the black paper recovered as any surface
// would be, with the white paper as the reference, comes out as
// black_albedo x ratio, an rd error of Error() = black_albedo |ratio - 1|.
// A photo on which the method misses a known reflectance by more than the
// goal cannot be trusted to meet it elsewhere (docs/stability.md).
struct PaperCheck {
  bool measured = false;  // both kinds of cell seen, enough pixels of each
  size_t white_pixels = 0, black_pixels = 0;
  double white_albedo = 0, black_albedo = 0;
  double white_radiance = 0, black_radiance = 0;  // means over the cells' pixels, channels averaged
  double white_scale = 1, black_scale = 1;
  double ratio = 1;
  double ratio_stderr = 0;  // from the scatter of the black cells' pixels (they dominate it)
  double Error() const { return measured ? black_albedo * std::abs(ratio - 1) : 0.0; }
};
PaperCheck CheckPaper(const DiffuseRecovery& diffuse, const PhotometricReference& paper, size_t min_pixels);

}  // namespace lumiere
