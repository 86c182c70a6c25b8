#include "core/inverse/inverse.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/base/error.h"
#include "core/base/relative_error.h"

namespace lumiere {

void DiffuseRecoveryOptions::Check() const {
  if (max_iterations < 1) throw std::invalid_argument("max iterations must be >= 1");
  if (!(tolerance > 0)) throw std::invalid_argument("tolerance must be positive");
  if (!(max_paper_error > 0)) throw std::invalid_argument("max_paper_error must be positive");
  if (!(derivative_tolerance > 0 && derivative_tolerance < 1))
    throw std::invalid_argument("derivative_tolerance must be in (0, 1)");
}

namespace {

// Least-squares scale s with v = s a S over the reference pixels (of one tag
// when `tag` >= 0).
double ReferenceScale(const PhotometricReference& ref, const Image& photo,
                      const std::vector<Eigen::Vector3f>& H, int tag) {
  double vs = 0, ss = 0;
  for (size_t k = 0; k < ref.pixels.size(); ++k) {
    if (tag >= 0 && ref.tag[k] != tag) continue;
    const size_t i = ref.pixels[k];
    for (int c = 0; c < 3; ++c) {
      const double predicted =
          ref.albedo[k] * H[i][c] / M_PI + (ref.emission.empty() ? 0.0 : ref.emission[k][c]);
      vs += photo.pixels[3 * i + c] * predicted;
      ss += predicted * predicted;
    }
  }
  return ss > 0 ? vs / ss : 0.0;
}

// Per channel, the least-squares scale photo / predicted over the paper.
Eigen::Vector3d PaperScale(const PhotometricReference& paper, const Image& radiance,
                           const std::vector<Eigen::Vector3f>& H) {
  Eigen::Vector3d vp = Eigen::Vector3d::Zero(), pp = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < paper.pixels.size(); ++k) {
    const size_t i = paper.pixels[k];
    for (int c = 0; c < 3; ++c) {
      const double predicted = paper.albedo[k] * H[i][c] / M_PI;
      vp[c] += radiance.pixels[3 * i + c] * predicted;
      pp[c] += predicted * predicted;
    }
  }
  Eigen::Vector3d s;
  for (int c = 0; c < 3; ++c) s[c] = pp[c] > 0 ? vp[c] / pp[c] : 0.0;
  return s;
}

// The forward render, with the mirrors' light when the constraints carry it.
ForwardResult Render(const ForwardModel& forward, const std::vector<Eigen::Vector3d>& rho,
                     const std::vector<Eigen::Vector3d>& Ke, const DiffuseConstraints* constraints) {
  if (!constraints || !constraints->light) return forward.Render(rho, Ke);
  const std::vector<Eigen::Vector3d> light = constraints->light->Irradiance(constraints->light_rs, Ke);
  const ReflectedLinks links = constraints->light->Links(constraints->light_rs);
  return forward.Render(rho, Ke, &light, &links);
}

// The derivatives of the indirect irradiance at `at` (rendered by Render
// with these rho and Ke), with the mirrors' light when the constraints carry it.
IndirectDerivatives Derivatives(const ForwardModel& forward, const std::vector<Eigen::Vector3d>& rho,
                                const std::vector<Eigen::Vector3d>& Ke, const DiffuseConstraints* constraints,
                                const ForwardResult& at, const std::vector<std::vector<int>>& groups,
                                double tolerance, const IndirectDerivatives* start) {
  if (!constraints || !constraints->light)
    return forward.Derivatives(rho, at.radiosity, groups, tolerance, nullptr, nullptr, start);
  const std::vector<Eigen::Vector3d> light = constraints->light->Irradiance(constraints->light_rs, Ke);
  const ReflectedLinks links = constraints->light->Links(constraints->light_rs);
  return forward.Derivatives(rho, at.radiosity, groups, tolerance, &light, &links, start);
}

// One run of RecoverDiffuse: the inputs, the unknowns, each pass's sums and
// the result, with one method per step.
class DiffuseRun {
 public:
  DiffuseRun(const ForwardModel& forward, const Image& photo, const std::vector<uint8_t>& usable,
             const DiffuseRecoveryOptions& options, const PhotometricReference* reference,
             const Progress& progress, const DiffuseConstraints* constraints,
             const PhotometricReference* paper)
      : forward_(forward),
        photo_(photo),
        options_(options),
        reference_(reference),
        progress_(progress),
        constraints_(constraints),
        paper_(paper),
        scene_(forward.scene()),
        g_(forward.pixels()),
        objects_(scene_.objects.size()),
        mview_(constraints ? constraints->mirror_view : nullptr) {
    if (photo.width != g_.width || photo.height != g_.height)
      throw std::invalid_argument("the photo and the camera differ in size");
    out_.objects.resize(objects_);
    out_.radiance = photo;
    if (reference && reference->pixels.empty())
      throw std::invalid_argument("the photometric reference has no pixel");
    out_.Ke = forward.SceneKe();
    members_.resize(objects_);
    for (size_t i = 0; i < g_.object.size(); ++i)
      if (usable[i] && g_.object[i] >= 0 && g_.element[i] >= 0 && g_.front[i])
        members_[g_.object[i]].push_back(i);
    // Observations through confirmed mirrors (usable entries hitting an object's front).
    if (constraints && (constraints->mirror_rd.size() != constraints->mirror_entries.size() ||
                        constraints->mirror_rs.size() != constraints->mirror_entries.size() ||
                        constraints->mirror_error.size() != constraints->mirror_entries.size()))
      throw std::invalid_argument("the mirror constraints' rd, rs and errors do not match their entries");
    mirrored_.resize(objects_);
    if (mview_)
      for (size_t u = 0; u < constraints->mirror_entries.size(); ++u) {
        const size_t k = constraints->mirror_entries[u];
        const int o = mview_->reflected.object[k];
        if (o >= 0 && mview_->reflected.element[k] >= 0 && mview_->reflected.front[k])
          mirrored_[o].push_back(u);
      }
  }

  DiffuseRecovery Run() {
    Classify();
    Unknowns();
    for (out_.iterations = 1; out_.iterations <= options_.max_iterations; ++out_.iterations) {
      const double moved = Pass();
      if (progress_ && !progress_(double(out_.iterations) / options_.max_iterations)) throw Cancelled();
      if (moved <= options_.tolerance) break;
    }
    out_.iterations = std::min(out_.iterations, options_.max_iterations);
    NoteUnobserved();
    for (size_t o : ke_fit_) out_.objects[o].Ke = out_.Ke[o];
    // The final render with the final reflectances, and each object's figures.
    Rerender();
    ScalePerTag();
    for (size_t o = 0; o < objects_; ++o) Figures(o);
    return std::move(out_);
  }

 private:
  bool Held(size_t o) const {
    return constraints_ && !constraints_->held.empty() && constraints_->held[o].has_value();
  }

  // Observation u through its mirror: the radiance of the surface hit,
  // (L - rd_m S_m) / rs_m, and S = H / pi there (irradiance of the hits given).
  std::pair<Eigen::Vector3d, Eigen::Vector3d> Through(
      size_t u, const std::vector<Eigen::Vector3f>& hit_irradiance) const {
    const size_t k = constraints_->mirror_entries[u], i = mview_->pixels[k];
    const Eigen::Vector3d Sm = out_.final.pixel_irradiance[i].cast<double>() / M_PI;
    const Eigen::Vector3d seen = (PixelRgb(out_.radiance, i) - constraints_->mirror_rd[u].cwiseProduct(Sm))
                                     .cwiseQuotient(constraints_->mirror_rs[u]);
    return {seen, hit_irradiance[k].cast<double>() / M_PI};
  }

  // The relative error of observation u's radiance `seen` (Through), as its
  // mirror's fit leaves it: the mirror rung's relative error beyond the
  // noise e_m over the share of the mirror pixel's light that is the
  // reflection, rs_m seen / L = (L - rd_m S_m) / L (1 for a perfect mirror; a
  // faint mirror term magnifies its error), that share at least 0.05.
  double ThroughError(size_t u, const Eigen::Vector3d& seen) const {
    const Eigen::Vector3d L = PixelRgb(out_.radiance, mview_->pixels[constraints_->mirror_entries[u]]);
    const double share = L.sum() > 0 ? constraints_->mirror_rs[u].cwiseProduct(seen).sum() / L.sum() : 1.0;
    return constraints_->mirror_error[u] / std::clamp(share, 0.05, 1.0);
  }

  // Each object's role: an emitter (EmitterKe), held, unobserved, or fitted.
  void Classify() {
    fit_.assign(objects_, false);
    for (size_t o = 0; o < objects_; ++o) {
      ObjectFit& f = out_.objects[o];
      f.pixels = members_[o].size();
      f.pixels_through_mirror = mirrored_[o].size();
      if (scene_.ObjectEmits(scene_.objects[o])) {
        f.role = ObjectRole::kEmitter;
        EmitterKe(o);
        f.Ke = out_.Ke[o];
      } else if (Held(o)) {
        f.role = ObjectRole::kHeld;
      } else if (f.pixels + f.pixels_through_mirror < options_.min_pixels) {
        f.role = ObjectRole::kUnobserved;
        f.reliable = false;
        f.why =
            std::to_string(f.pixels) + " usable pixels" +
            (mview_ ? " (" + std::to_string(f.pixels_through_mirror) + " through mirrors)" : std::string()) +
            ", fewer than " + std::to_string(options_.min_pixels);
      } else {
        fit_[o] = true;
      }
    }
  }

  // An emitter's Ke: known from the MTL, or the mean of its usable pixels,
  // or (unseen) fitted to the paper.
  void EmitterKe(size_t o) {
    ObjectFit& f = out_.objects[o];
    if (!scene_.ObjectKeUnknown(scene_.objects[o])) return;
    if (members_[o].empty()) {
      // Unseen: a free parameter, scaled each pass so that the tags' paper
      // of known albedo matches the photo (the solution is linear in the
      // emission), which needs the exposure known and the paper seen.
      if (!paper_ || reference_ || paper_->pixels.empty() || !paper_->emission.empty())
        throw std::runtime_error(
            scene_.objects[o].name +
            ": an emitter of unknown radiance (Ke -1 -1 -1) with no "
            "usable (unsaturated) pixel, and no tags' paper of known albedo in a photo of "
            "known exposure_scale to fit it to: give its Ke, or show it, or the tags");
      ke_fit_.push_back(o);
      out_.Ke[o] = Eigen::Vector3d::Ones();
      f.why = "Ke fitted so that the tags' paper of known albedo matches the photo (the emitter is not seen)";
    } else {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (size_t i : members_[o]) sum += PixelRgb(out_.radiance, i);
      out_.Ke[o] = sum / double(members_[o].size());
      f.why = "Ke estimated as the mean radiance of " + std::to_string(members_[o].size()) +
              " unsaturated pixels";
    }
  }

  // The reflectances to start from, the unobserved objects (fitted to the
  // paper when it can fix them) and kJoint's unknowns: each fitted object's
  // rd, then the unobserved objects' shared rd (fitted to the paper, or held
  // at the observed mean); one derivative group per unknown.
  void Unknowns() {
    out_.rho.assign(objects_, Eigen::Vector3d::Constant(0.5));
    for (size_t o = 0; o < objects_; ++o)
      if (Held(o)) out_.rho[o] = *constraints_->held[o];
    FillUnobserved();
    for (size_t o = 0; o < objects_; ++o)
      if (out_.objects[o].role == ObjectRole::kUnobserved) unobserved_.push_back(o);
    // (The paper fixes one unknown: the unseen emitters' Ke when there are any.)
    paper_fit_ = paper_ && !reference_ && !paper_->pixels.empty() && paper_->emission.empty() &&
                 !unobserved_.empty() && ke_fit_.empty();
    last_step_.assign(objects_, Eigen::Vector3d::Zero());
    for (size_t o = 0; o < objects_; ++o)
      if (fit_[o]) groups_.push_back({int(o)});
    fitted_groups_ = int(groups_.size());
    // Else kJoint holds their rd at the observed mean of the solution, not
    // of the first pass: its condition is one more row of the Newton system
    // (none without a fitted object of some area: they keep FillUnobserved's).
    mean_fit_ =
        !paper_fit_ && !unobserved_.empty() && options_.solver == DiffuseSolver::kJoint && FittedArea() > 0;
    if (paper_fit_ || mean_fit_) groups_.emplace_back(unobserved_.begin(), unobserved_.end());
    sum_ls_.resize(objects_), sum_ss_.resize(objects_), sum_ls_scaled_.resize(objects_);
  }

  // The fitted objects' area, and their area-weighted mean rd (0.5 without
  // any area).
  double FittedArea() const {
    double area = 0;
    for (size_t o = 0; o < objects_; ++o)
      if (fit_[o]) area += scene_.objects[o].Area();
    return area;
  }
  Eigen::Vector3d ObservedMean() const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (size_t o = 0; o < objects_; ++o)
      if (fit_[o]) sum += scene_.objects[o].Area() * out_.rho[o];
    const double area = FittedArea();
    return area > 0 ? Eigen::Vector3d(sum / area) : Eigen::Vector3d::Constant(0.5);
  }

  // The unobserved objects (and any not fitted nor held): the observed
  // objects' area-weighted mean rd.
  void FillUnobserved() {
    const Eigen::Vector3d mean = ObservedMean();
    for (size_t o = 0; o < objects_; ++o)
      if (!fit_[o] && !Held(o)) out_.rho[o] = mean;
  }

  // The unobserved objects' shared rd, one secant step towards the paper's
  // scale 1 (the iteration's, where kJoint's Newton step fails). Returns
  // the largest move.
  double FitToPaper() {
    const Eigen::Vector3d shared = out_.rho[unobserved_[0]];
    const Eigen::Vector3d s = PaperScale(*paper_, out_.radiance, out_.final.pixel_irradiance);
    Eigen::Vector3d delta;
    for (int c = 0; c < 3; ++c) delta[c] = shared[c] < 0.9 ? 0.05 : -0.05;
    std::vector<Eigen::Vector3d> probe = out_.rho;
    for (size_t o : unobserved_) probe[o] = shared + delta;
    out_.final = ForwardResult();  // the next pass renders anew: not held beside the probe's render
    const Eigen::Vector3d s2 =
        PaperScale(*paper_, out_.radiance, Render(forward_, probe, out_.Ke, constraints_).pixel_irradiance);
    ++out_.solves;
    Eigen::Vector3d next = shared;
    for (int c = 0; c < 3; ++c) {
      const double slope = (s2[c] - s[c]) / delta[c];  // negative: more light, a smaller scale
      if (!(-slope > kPaperSensitivity) || !(s[c] > 0)) continue;
      double step = (1.0 - s[c]) / slope;
      if (step * paper_step_[c] < 0) step *= 0.5;
      paper_step_[c] = step;
      next[c] = std::clamp(shared[c] + step, 0.0, kPaperFitRdBound);
      paper_fitted_[c] = 1;
    }
    for (size_t o : unobserved_) out_.rho[o] = next;
    return (next - shared).cwiseAbs().maxCoeff();
  }

  // The last render is released before the next is made: two at once were
  // the peak of recover's memory.
  void Rerender() {
    out_.final = ForwardResult();
    out_.final = Render(forward_, out_.rho, out_.Ke, constraints_);
    ++out_.solves;
  }

  // One pass: render, scale the unseen emitters and the photo, sum each
  // object's least-squares terms, and step the reflectances (kJoint's
  // Newton step after the first pass, else the iteration). Returns the
  // largest move.
  double Pass() {
    Rerender();
    double moved = 0;
    if (!ke_fit_.empty()) {
      // One scale for all unseen emitters (their ratio stays 1 : 1).
      const Eigen::Vector3d s = PaperScale(*paper_, out_.radiance, out_.final.pixel_irradiance);
      if (!(s.minCoeff() > 0))
        throw std::runtime_error(
            "the tags' paper gives no scale for the unseen emitters' Ke (no light reaches it)");
      for (size_t o : ke_fit_) out_.Ke[o] = out_.Ke[o].cwiseProduct(s);
      moved = (s - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff();
      Rerender();
    }
    if (reference_) {
      const double s = ReferenceScale(*reference_, photo_, out_.final.pixel_irradiance, -1);
      if (!(s > 0))
        throw std::runtime_error(reference_->source + " gives no photometric scale (no light reaches it)");
      out_.scale = s;
      for (size_t i = 0; i < out_.radiance.pixels.size(); ++i)
        out_.radiance.pixels[i] = float(photo_.pixels[i] / s);
    }
    out_.error_per_iteration.push_back(Sums());
    // The first pass is the iteration's in both (a start near the answer,
    // and the unobserved objects' mean after it).
    const bool joint = options_.solver == DiffuseSolver::kJoint && out_.iterations > 1;
    const double joint_moved = joint ? JointStep() : -1.0;
    last_joint_move_ = joint_moved;
    if (joint && joint_moved < 0) ++out_.joint_fallbacks;
    moved = std::max(moved, joint_moved >= 0 ? joint_moved : IterationStep());
    // The unobserved objects' default is the observed mean after the first
    // pass; kJoint's Newton step then keeps it the mean of the solution (its
    // MeanRows) or fits it to the paper. The iteration freezes it (updated
    // every pass it feeds back into the objects lit mostly by them, a
    // ceiling, and the loop oscillates), or fits it to the paper.
    if (out_.iterations == 1)
      FillUnobserved();
    else if (paper_fit_ && joint_moved < 0)
      moved = std::max(moved, FitToPaper());
    return moved;
  }

  // This pass's least-squares sums per fitted object and channel (photo
  // radiance x S, S^2, and the photo's part that scales with 1 / s), and
  // each object's error (object_error_per_iteration). Returns the error over
  // all the fitted objects' pixels.
  double Sums() {
    RelativeL1 total;
    if (mview_) hit_irradiance_ = PixelIrradiance(mview_->reflected, out_.final.indirect_vertex, out_.Ke);
    std::vector<double>& object_error = out_.object_error_per_iteration.emplace_back(objects_, -1.0);
    const Image& radiance = out_.radiance;
    for (size_t o = 0; o < objects_; ++o) {
      if (!fit_[o]) continue;
      RelativeL1 own;
      Eigen::Vector3d& ls = sum_ls_[o];
      Eigen::Vector3d& ss = sum_ss_[o];
      // The part of ls that scales as 1 / s: the photo's radiance, through the mirrors too.
      Eigen::Vector3d& scaled = sum_ls_scaled_[o];
      ls.setZero(), ss.setZero(), scaled.setZero();
      for (size_t u : mirrored_[o]) {
        const auto [seen, S] = Through(u, hit_irradiance_);
        ls += seen.cwiseProduct(S);
        ss += S.cwiseProduct(S);
      }
      for (size_t u : mirrored_[o]) {
        const auto [seen, S] = Through(u, hit_irradiance_);
        const size_t i = mview_->pixels[constraints_->mirror_entries[u]];
        scaled += (PixelRgb(radiance, i).cwiseQuotient(constraints_->mirror_rs[u])).cwiseProduct(S);
      }
      for (size_t i : members_[o]) {
        const Eigen::Vector3d S = out_.final.pixel_irradiance[i].cast<double>() / M_PI;
        for (int c = 0; c < 3; ++c) {
          ls[c] += radiance.pixels[3 * i + c] * S[c];
          scaled[c] += radiance.pixels[3 * i + c] * S[c];
          ss[c] += S[c] * S[c];
          own.Add(radiance.pixels[3 * i + c], out_.rho[o][c] * S[c]);
        }
      }
      total.difference += own.difference, total.measured += own.measured;
      if (!members_[o].empty()) object_error[o] = own.Value();
    }
    return total.Value();
  }

  // The iteration's step: each fitted object's rd to its least-squares
  // value under the current light. Returns the largest move.
  double IterationStep() {
    double moved = 0;
    for (size_t o = 0; o < objects_; ++o) {
      if (!fit_[o]) continue;
      Eigen::Vector3d rd;
      for (int c = 0; c < 3; ++c) {
        const double target = sum_ss_[o][c] > 0 ? std::clamp(sum_ls_[o][c] / sum_ss_[o][c], 0.0, 1.0) : 0.0;
        double step = target - out_.rho[o][c];
        // An update that reverses the last one is oscillating (objects lit
        // mostly by each other feed back): take half the step.
        if (step * last_step_[o][c] < 0) step *= 0.5;
        last_step_[o][c] = step;
        rd[c] = out_.rho[o][c] + step;
      }
      moved = std::max(moved, (rd - out_.rho[o]).cwiseAbs().maxCoeff());
      out_.rho[o] = rd;
    }
    return moved;
  }

  // One Newton step on every least-squares condition at once (kJoint; see
  // DiffuseSolver). Per channel c and unknown k, with S = H / pi and L the
  // photo's radiance (photo / s with a reference):
  //   g_o = sum_p L_p S_p - rd_o sum_p S_p^2 (the mirrors' observations alike),
  //   dg_o/dx_k = sum_p (dL_p S_p + L_p dS_p) - [o = k] sum_p S_p^2 - 2 rd_o sum_p S_p dS_p,
  //   dL_p = -L_p ds / s,  ds = sum_q (v_q - 2 s P_q) a_q dS_q / sum_q P_q^2
  // over the reference's pixels q (P = a S + e: the scale couples the
  // channels); the paper's condition on the unobserved rd u:
  //   h = sum_q v_q P_q - sum_q P_q^2 (its scale photo / predicted is 1),
  // or, where the paper does not fit it, the observed mean's (MeanRows).
  // Returns the largest move, or -1 where the system has no solution.
  double JointStep() {
    const int m = int(groups_.size()), N = 3 * m;
    // The derivatives anew after a large step only: a small step hardly
    // changes them, and Newton with the last ones (the chord method) still
    // converges, linearly at a rate about their change.
    if (derivatives_.groups == 0 || last_joint_move_ > kJointRefresh) {
      derivatives_ = Derivatives(forward_, out_.rho, out_.Ke, constraints_, out_.final, groups_,
                                 options_.derivative_tolerance, &derivatives_);
      out_.derivative_solves += m;
      out_.derivative_sweeps += derivatives_.sweeps;
    }
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(N, N);
    Eigen::VectorXd cond = Eigen::VectorXd::Zero(N);
    ObjectRows(ScaleDerivatives(), &J, &cond);
    const Eigen::Vector3i paper_free = paper_fit_  ? PaperRows(&J, &cond)
                                       : mean_fit_ ? MeanRows(&J, &cond)
                                                   : Eigen::Vector3i::Zero();
    Eigen::VectorXd delta = J.colPivHouseholderQr().solve(-cond);
    if (!delta.allFinite() || (J * delta + cond).norm() > 1e-6 * std::max(cond.norm(), 1e-300)) return -1.0;
    if (HoldAtBounds(delta, paper_free, &J, &cond)) {
      delta = J.colPivHouseholderQr().solve(-cond);
      if (!delta.allFinite()) return -1.0;
    }
    return Apply(delta, paper_free);
  }

  // d(scale) / d(unknown), per unknown and channel (zero without a reference).
  Eigen::VectorXd ScaleDerivatives() const {
    const int m = int(groups_.size());
    Eigen::VectorXd ds = Eigen::VectorXd::Zero(3 * m);
    if (!reference_) return ds;
    const std::vector<Eigen::Vector3f>& H = out_.final.pixel_irradiance;
    auto predicted = [&](size_t q, size_t i, int c) {
      return reference_->albedo[q] * H[i][c] / M_PI +
             (reference_->emission.empty() ? 0.0 : reference_->emission[q][c]);
    };
    double pp = 0;
    for (size_t q = 0; q < reference_->pixels.size(); ++q)
      for (int c = 0; c < 3; ++c)
        pp += predicted(q, reference_->pixels[q], c) * predicted(q, reference_->pixels[q], c);
    for (size_t q = 0; q < reference_->pixels.size(); ++q) {
      const size_t i = reference_->pixels[q];
      for (int k = 0; k < m; ++k) {
        const Eigen::Vector3d dS = derivatives_.At(g_, i, k) / M_PI;
        for (int c = 0; c < 3; ++c)
          ds[3 * k + c] += (photo_.pixels[3 * i + c] - 2 * out_.scale * predicted(q, i, c)) *
                           reference_->albedo[q] * dS[c];
      }
    }
    return ds / pp;
  }

  // The fitted objects' rows of the Newton system: g_o and its derivatives.
  void ObjectRows(const Eigen::VectorXd& ds, Eigen::MatrixXd* J, Eigen::VectorXd* cond) const {
    const int m = int(groups_.size());
    const std::vector<Eigen::Vector3f>& H = out_.final.pixel_irradiance;
    for (int r = 0; r < fitted_groups_; ++r) {
      const size_t o = size_t(groups_[r][0]);
      const Eigen::Vector3d rd = out_.rho[o];
      for (int c = 0; c < 3; ++c) {
        (*cond)[3 * r + c] = sum_ls_[o][c] - rd[c] * sum_ss_[o][c];
        (*J)(3 * r + c, 3 * r + c) -= sum_ss_[o][c];
        if (reference_) J->row(3 * r + c) -= sum_ls_scaled_[o][c] / out_.scale * ds.transpose();
      }
      for (size_t i : members_[o]) {
        const Eigen::Vector3d S = H[i].cast<double>() / M_PI;
        const Eigen::Vector3d w = PixelRgb(out_.radiance, i) - 2 * rd.cwiseProduct(S);
        for (int k = 0; k < m; ++k) {
          const Eigen::Vector3d dS = derivatives_.At(g_, i, k) / M_PI;
          for (int c = 0; c < 3; ++c) (*J)(3 * r + c, 3 * k + c) += w[c] * dS[c];
        }
      }
      for (size_t u : mirrored_[o]) {
        // seen = (L_m - rd_m S_m) / rs_m at the mirror's pixel, S at the hit.
        const auto [seen, S] = Through(u, hit_irradiance_);
        const size_t e = constraints_->mirror_entries[u], i = mview_->pixels[e];
        const Eigen::Vector3d w = seen - 2 * rd.cwiseProduct(S);
        const Eigen::Vector3d ratio = constraints_->mirror_rd[u].cwiseQuotient(constraints_->mirror_rs[u]);
        for (int k = 0; k < m; ++k) {
          const Eigen::Vector3d dSm = derivatives_.At(g_, i, k) / M_PI;
          const Eigen::Vector3d dS = derivatives_.At(mview_->reflected, e, k) / M_PI;
          for (int c = 0; c < 3; ++c) (*J)(3 * r + c, 3 * k + c) += w[c] * dS[c] - ratio[c] * dSm[c] * S[c];
        }
      }
      for (int c = 0; c < 3; ++c)
        if (!(sum_ss_[o][c] > 0)) {  // no light on it: rd 0, as the iteration's
          J->row(3 * r + c).setZero();
          (*J)(3 * r + c, 3 * r + c) = 1;
          (*cond)[3 * r + c] = -rd[c];
        }
    }
  }

  // The paper's rows (the unobserved objects' shared rd); per channel, 1
  // where the paper is sensitive enough to fix it, else the mean kept.
  Eigen::Vector3i PaperRows(Eigen::MatrixXd* J, Eigen::VectorXd* cond) const {
    const int m = int(groups_.size()), r = fitted_groups_;
    const std::vector<Eigen::Vector3f>& H = out_.final.pixel_irradiance;
    Eigen::VectorXd pp_row = Eigen::VectorXd::Zero(3 * m);
    Eigen::Vector3d vp = Eigen::Vector3d::Zero(), pp = Eigen::Vector3d::Zero();
    for (size_t q = 0; q < paper_->pixels.size(); ++q) {
      const size_t i = paper_->pixels[q];
      const double a = paper_->albedo[q];
      for (int c = 0; c < 3; ++c) {
        const double P = a * H[i][c] / M_PI, v = out_.radiance.pixels[3 * i + c];
        vp[c] += v * P, pp[c] += P * P;
      }
    }
    const Eigen::Vector3d s = vp.cwiseQuotient(pp);
    for (size_t q = 0; q < paper_->pixels.size(); ++q) {
      const size_t i = paper_->pixels[q];
      const double a = paper_->albedo[q];
      for (int k = 0; k < m; ++k) {
        const Eigen::Vector3d dS = derivatives_.At(g_, i, k) / M_PI;
        for (int c = 0; c < 3; ++c) {
          const double P = a * H[i][c] / M_PI, v = out_.radiance.pixels[3 * i + c];
          (*J)(3 * r + c, 3 * k + c) += (v - 2 * P) * a * dS[c];
          // d(scale)/du: the iteration's sensitivity test.
          if (k == r) pp_row[3 * r + c] += (v - 2 * s[c] * P) * a * dS[c];
        }
      }
    }
    Eigen::Vector3i paper_free = Eigen::Vector3i::Zero();
    for (int c = 0; c < 3; ++c) {
      (*cond)[3 * r + c] = vp[c] - pp[c];
      const double slope = pp[c] > 0 ? pp_row[3 * r + c] / pp[c] : 0.0;
      if (-slope > kPaperSensitivity && s[c] > 0) {
        paper_free[c] = 1;
        continue;
      }
      J->row(3 * r + c).setZero();  // the mean default kept
      (*J)(3 * r + c, 3 * r + c) = 1;
      (*cond)[3 * r + c] = 0;
    }
    return paper_free;
  }

  // The unobserved objects' rows when the paper does not fit them: their
  // shared rd u is the fitted objects' area-weighted mean,
  //   u - sum_o A_o rd_o / sum_o A_o = 0,
  // in every channel.
  Eigen::Vector3i MeanRows(Eigen::MatrixXd* J, Eigen::VectorXd* cond) const {
    const int r = fitted_groups_;
    const double area = FittedArea();  // over 0 (mean_fit_)
    const Eigen::Vector3d residual = out_.rho[unobserved_[0]] - ObservedMean();
    for (int c = 0; c < 3; ++c) {
      for (int k = 0; k < fitted_groups_; ++k)
        (*J)(3 * r + c, 3 * k + c) = -scene_.objects[size_t(groups_[k][0])].Area() / area;
      (*J)(3 * r + c, 3 * r + c) = 1;
      (*cond)[3 * r + c] = residual[c];
    }
    return Eigen::Vector3i::Ones();
  }

  // Unknowns the step takes past a bound (rd in [0, 1], the unobserved one
  // in [0, SharedBound()]) are held there and the others solved again (an active
  // set, once): a step computed for a move that cannot happen moves the
  // others wrongly. True when one was.
  bool HoldAtBounds(const Eigen::VectorXd& delta, const Eigen::Vector3i& paper_free, Eigen::MatrixXd* J,
                    Eigen::VectorXd* cond) const {
    bool bounded = false;
    for (int r = 0; r < int(groups_.size()); ++r)
      for (int c = 0; c < 3; ++c) {
        const bool shared = r == fitted_groups_;
        // (The observed mean of rd held in [0, 1] is in [0, 1]: not held.)
        if (shared && (!paper_free[c] || mean_fit_)) continue;
        const double now = out_.rho[size_t(shared ? unobserved_[0] : groups_[r][0])][c];
        const double to = std::clamp(now + delta[3 * r + c], 0.0, shared ? SharedBound() : 1.0);
        if (to == now + delta[3 * r + c]) continue;
        J->row(3 * r + c).setZero();
        (*J)(3 * r + c, 3 * r + c) = 1;
        (*cond)[3 * r + c] = now - to;
        bounded = true;
      }
    return bounded;
  }

  // The unobserved objects' shared rd's upper bound: fitted to the paper,
  // kPaperFitRdBound; their observed mean, 1 as any rd's.
  double SharedBound() const { return paper_fit_ ? kPaperFitRdBound : 1.0; }

  // The step applied to the reflectances; returns the largest move.
  double Apply(const Eigen::VectorXd& delta, const Eigen::Vector3i& paper_free) {
    double moved = 0;
    for (int r = 0; r < fitted_groups_; ++r) {
      const size_t o = size_t(groups_[r][0]);
      const Eigen::Vector3d rd = (out_.rho[o] + delta.segment<3>(3 * r)).cwiseMax(0.0).cwiseMin(1.0);
      moved = std::max(moved, (rd - out_.rho[o]).cwiseAbs().maxCoeff());
      out_.rho[o] = rd;
    }
    if (paper_fit_ || mean_fit_) {
      const Eigen::Vector3d shared = out_.rho[unobserved_[0]];
      Eigen::Vector3d next = shared;
      for (int c = 0; c < 3; ++c)
        if (paper_free[c]) {
          next[c] = std::clamp(shared[c] + delta[3 * fitted_groups_ + c], 0.0, SharedBound());
          if (paper_fit_) paper_fitted_[c] = 1;
        }
      for (size_t o : unobserved_) out_.rho[o] = next;
      moved = std::max(moved, (next - shared).cwiseAbs().maxCoeff());
    }
    return moved;
  }

  // How the unobserved objects' rd was found, when the paper could fit it.
  void NoteUnobserved() {
    if (!paper_fit_) return;
    for (size_t o : unobserved_)  // at a bound to within 1e-6 (a step may stop a hair inside it)
      out_.unobserved_fit_at_bound |=
          paper_fitted_.minCoeff() != 0 &&
          (out_.rho[o].maxCoeff() >= kPaperFitRdBound - 1e-6 || out_.rho[o].minCoeff() <= 1e-6);
    for (size_t o : unobserved_) {
      ObjectFit& f = out_.objects[o];
      if (paper_fitted_.minCoeff() == 0)
        f.why +=
            "; rd the observed objects' mean (their light hardly reaches the tags' paper, so the "
            "paper cannot fix it)";
      else if (out_.unobserved_fit_at_bound)
        f.why +=
            "; rd fitted to the tags' paper of known albedo, and at its bound: the paper asks for light the "
            "unobserved objects cannot give, so the forward model misses light elsewhere";
      else
        f.why +=
            "; rd fitted with the other unobserved objects so that the tags' paper of known albedo matches "
            "the photo";
    }
  }

  // Each tag's own photometric scale (how well the tags agree).
  void ScalePerTag() {
    if (!reference_) return;
    std::vector<int> tags = reference_->tag;
    std::sort(tags.begin(), tags.end());
    tags.erase(std::unique(tags.begin(), tags.end()), tags.end());
    for (int t : tags)
      if (t >= 0)
        out_.scale_per_tag.emplace_back(t,
                                        ReferenceScale(*reference_, photo_, out_.final.pixel_irradiance, t));
  }

  // Object o's final figures: rd, its error and rd's standard error.
  void Figures(size_t o) {
    ObjectFit& f = out_.objects[o];
    f.rd = out_.rho[o];
    RelativeL1 e;
    Eigen::Vector3d residual2 = Eigen::Vector3d::Zero(), ss = Eigen::Vector3d::Zero();
    for (size_t i : members_[o]) {
      const Eigen::Vector3d S = out_.final.pixel_irradiance[i].cast<double>() / M_PI;
      for (int c = 0; c < 3; ++c) {
        const double measured = out_.radiance.pixels[3 * i + c],
                     synthetic = out_.final.image.pixels[3 * i + c];
        e.Add(measured, synthetic);
        residual2[c] += (measured - synthetic) * (measured - synthetic);
        ss[c] += S[c] * S[c];
      }
    }
    if (members_[o].empty() && !mirrored_[o].empty()) {
      // Seen only through mirrors: the error of the observations there.
      const auto irradiance = PixelIrradiance(mview_->reflected, out_.final.indirect_vertex, out_.Ke);
      double relative = 0;
      for (size_t u : mirrored_[o]) {
        const auto [seen, S] = Through(u, irradiance);
        const Eigen::Vector3d r = seen - out_.rho[o].cwiseProduct(S);
        e.Add(seen, Eigen::Vector3d(out_.rho[o].cwiseProduct(S)));
        residual2 += r.cwiseProduct(r);
        ss += S.cwiseProduct(S);
        relative += ThroughError(u, seen) / double(mirrored_[o].size());
      }
      f.through_mirror_rd_error = std::sqrt(out_.rho[o].squaredNorm() / 3) * relative;
    }
    f.error = e.Value();
    // Least-squares standard error: sigma / sqrt(sum S^2), sigma from the
    // residuals (pixels treated as independent, so a lower bound).
    const size_t n = members_[o].empty() ? mirrored_[o].size() : members_[o].size();
    if (fit_[o] && n > 1)
      for (int c = 0; c < 3; ++c)
        f.rd_stderr[c] = ss[c] > 0 ? std::sqrt(residual2[c] / (n - 1) / ss[c]) : 0.0;
  }

  // The inputs.
  const ForwardModel& forward_;
  const Image& photo_;
  const DiffuseRecoveryOptions& options_;
  const PhotometricReference* reference_;
  const Progress& progress_;
  const DiffuseConstraints* constraints_;
  const PhotometricReference* paper_;
  const Scene& scene_;
  const PixelGeometry& g_;
  const size_t objects_;
  const SpecularView* mview_;  // the confirmed mirrors' view, or null

  // Per object: its usable pixels, its observations through the mirrors
  // (indices into constraints_->mirror_entries), whether its rd is fitted.
  std::vector<std::vector<size_t>> members_, mirrored_;
  std::vector<bool> fit_;
  std::vector<size_t> ke_fit_;      // the unseen emitters of unknown Ke
  std::vector<size_t> unobserved_;  // the unobserved objects
  bool paper_fit_ = false;          // their shared rd fitted to the paper
  bool mean_fit_ = false;           // or held at the fitted objects' mean by kJoint
  Eigen::Vector3d paper_step_ = Eigen::Vector3d::Zero();
  Eigen::Vector3i paper_fitted_ = Eigen::Vector3i::Zero();  // per channel: 1 once a step was taken
  std::vector<Eigen::Vector3d> last_step_;                  // the iteration's last step per object
  // kJoint: the unknowns' groups (the fitted objects' first, then the
  // unobserved objects' shared rd when paper_fit_ or mean_fit_).
  std::vector<std::vector<int>> groups_;
  int fitted_groups_ = 0;
  IndirectDerivatives derivatives_;
  double last_joint_move_ = 1;
  // Per object and channel: this pass's least-squares sums (photo radiance
  // x S, S^2), and of the photo's part that scales with 1 / s.
  std::vector<Eigen::Vector3d> sum_ls_, sum_ss_, sum_ls_scaled_;
  std::vector<Eigen::Vector3f> hit_irradiance_;  // at the mirrors' hits, this pass
  DiffuseRecovery out_;
};

}  // namespace

DiffuseRecovery RecoverDiffuse(const ForwardModel& forward, const Image& photo,
                               const std::vector<uint8_t>& usable, const DiffuseRecoveryOptions& options,
                               const PhotometricReference* reference, const Progress& progress,
                               const DiffuseConstraints* constraints, const PhotometricReference* paper) {
  options.Check();
  return DiffuseRun(forward, photo, usable, options, reference, progress, constraints, paper).Run();
}

PaperCheck CheckPaper(const DiffuseRecovery& diffuse, const PhotometricReference& paper, size_t min_pixels) {
  PaperCheck out;
  if (paper.pixels.empty() || !paper.emission.empty()) return out;
  const double white = *std::max_element(paper.albedo.begin(), paper.albedo.end());
  const double black = *std::min_element(paper.albedo.begin(), paper.albedo.end());
  if (!(black < white)) return out;
  // Per kind of cell (0 white, 1 black): sums for the least-squares scale
  // sum v p / sum p^2, p = albedo x S, and for the mean radiance.
  double vp[2] = {0, 0}, pp[2] = {0, 0}, v[2] = {0, 0};
  size_t n[2] = {0, 0};
  auto value = [&](size_t k, int c) { return double(diffuse.radiance.pixels[3 * paper.pixels[k] + c]); };
  auto predicted = [&](size_t k, int c) {
    return paper.albedo[k] * diffuse.final.pixel_irradiance[paper.pixels[k]][c] / M_PI;
  };
  for (size_t k = 0; k < paper.pixels.size(); ++k) {
    const int kind = paper.albedo[k] == white ? 0 : 1;
    ++n[kind];
    for (int c = 0; c < 3; ++c) {
      const double p = predicted(k, c);
      vp[kind] += value(k, c) * p, pp[kind] += p * p, v[kind] += value(k, c);
    }
  }
  out.white_pixels = n[0], out.black_pixels = n[1];
  out.white_albedo = white, out.black_albedo = black;
  if (n[0] < min_pixels || n[1] < min_pixels || pp[0] <= 0 || pp[1] <= 0 || vp[0] <= 0) return out;
  out.measured = true;
  out.white_scale = vp[0] / pp[0], out.black_scale = vp[1] / pp[1];
  out.white_radiance = v[0] / (3.0 * n[0]), out.black_radiance = v[1] / (3.0 * n[1]);
  out.ratio = out.black_scale / out.white_scale;
  // Standard error of the black scale: sqrt(sum r^2 / (m - 1) / sum p^2)
  // over its m pixel channels (pixels treated as independent), relative to
  // the white scale, whose own is smaller by about the albedo ratio.
  double r2 = 0;
  for (size_t k = 0; k < paper.pixels.size(); ++k)
    if (paper.albedo[k] != white)
      for (int c = 0; c < 3; ++c) {
        const double r = value(k, c) - out.black_scale * predicted(k, c);
        r2 += r * r;
      }
  const double m = 3.0 * n[1];
  out.ratio_stderr = std::sqrt(r2 / (m - 1) / pp[1]) / out.white_scale;
  return out;
}

}  // namespace lumiere
