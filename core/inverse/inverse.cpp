#include "core/inverse/inverse.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/base/error.h"

namespace lumiere {

void DiffuseRecoveryOptions::Check() const {
  if (max_iterations < 1) throw std::invalid_argument("max iterations must be >= 1");
  if (!(tolerance > 0)) throw std::invalid_argument("tolerance must be positive");
  if (!(max_paper_error > 0)) throw std::invalid_argument("max_paper_error must be positive");
  if (!(derivative_tolerance > 0 && derivative_tolerance < 1))
    throw std::invalid_argument("derivative_tolerance must be in (0, 1)");
}

namespace {

// The spec's error over a set of pixels: sum |photo - synthetic| / sum photo.
struct ErrorSum {
  double difference = 0, photo = 0;
  double Value() const { return photo > 0 ? difference / photo : 0.0; }
};

}  // namespace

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

}  // namespace

DiffuseRecovery RecoverDiffuse(const ForwardModel& forward, const Image& photo,
                               const std::vector<uint8_t>& usable, const DiffuseRecoveryOptions& options,
                               const PhotometricReference* reference, const Progress& progress,
                               const DiffuseConstraints* constraints, const PhotometricReference* paper) {
  options.Check();
  const Scene& scene = forward.scene();
  const PixelGeometry& g = forward.pixels();
  const size_t objects = scene.objects.size(), pixels = g.object.size();
  if (photo.width != g.width || photo.height != g.height)
    throw std::invalid_argument("the photo and the camera differ in size");

  DiffuseRecovery out;
  out.objects.resize(objects);
  out.radiance = photo;
  Image& radiance = out.radiance;
  if (reference && reference->pixels.empty())
    throw std::invalid_argument("the photometric reference has no pixel");
  out.Ke = forward.SceneKe();
  std::vector<std::vector<size_t>> members(objects);
  for (size_t i = 0; i < pixels; ++i)
    if (usable[i] && g.object[i] >= 0 && g.element[i] >= 0 && g.front[i]) members[g.object[i]].push_back(i);

  // Observations through confirmed mirrors (usable entries hitting an object's front).
  std::vector<std::vector<size_t>> mirrored(objects);  // indices into constraints->mirror_entries
  const SpecularView* mview = constraints ? constraints->mirror_view : nullptr;
  if (mview)
    for (size_t u = 0; u < constraints->mirror_entries.size(); ++u) {
      const size_t k = constraints->mirror_entries[u];
      const int o = mview->reflected.object[k];
      if (o >= 0 && mview->reflected.element[k] >= 0 && mview->reflected.front[k]) mirrored[o].push_back(u);
    }
  auto held = [&](size_t o) {
    return constraints && !constraints->held.empty() && constraints->held[o].has_value();
  };
  // Observation u through its mirror: the radiance of the surface hit,
  // (L - rd_m S_m) / rs_m, and S = H / pi there (irradiance of the hits given).
  auto through = [&](size_t u, const std::vector<Eigen::Vector3f>& hit_irradiance) {
    const size_t k = constraints->mirror_entries[u], i = mview->pixels[k];
    const Eigen::Vector3d Sm = out.final.pixel_irradiance[i].cast<double>() / M_PI;
    const Eigen::Vector3d L(radiance.pixels[3 * i], radiance.pixels[3 * i + 1], radiance.pixels[3 * i + 2]);
    const Eigen::Vector3d seen =
        (L - constraints->mirror_rd[u].cwiseProduct(Sm)).cwiseQuotient(constraints->mirror_rs[u]);
    return std::pair<Eigen::Vector3d, Eigen::Vector3d>(seen, hit_irradiance[k].cast<double>() / M_PI);
  };

  // Emitters: known Ke from the MTL, or the mean of their usable pixels, or
  // (unseen) fitted to the paper.
  std::vector<bool> fit(objects, false);
  std::vector<size_t> ke_fit;
  for (size_t o = 0; o < objects; ++o) {
    ObjectFit& f = out.objects[o];
    f.pixels = members[o].size();
    f.pixels_through_mirror = mirrored[o].size();
    if (scene.ObjectEmits(scene.objects[o])) {
      f.model = "emitter";
      bool unknown = false;
      for (const Polygon& p : scene.objects[o].polygons)
        if (const Material* m = scene.MaterialOf(p); m && m->ke_unknown) unknown = true;
      if (unknown) {
        if (members[o].empty()) {
          // Unseen: a free parameter, scaled each pass so that the tags' paper
          // of known albedo matches the photo (the solution is linear in the
          // emission), which needs the exposure known and the paper seen.
          if (!paper || reference || paper->pixels.empty() || !paper->emission.empty())
            throw std::runtime_error(
                scene.objects[o].name +
                ": an emitter of unknown radiance (Ke -1 -1 -1) with no "
                "usable (unsaturated) pixel, and no tags' paper of known albedo in a photo of "
                "known exposure_scale to fit it to: give its Ke, or show it, or the tags");
          ke_fit.push_back(o);
          out.Ke[o] = Eigen::Vector3d::Ones();
          f.why =
              "Ke fitted so that the tags' paper of known albedo matches the photo (the emitter is not seen)";
        } else {
          Eigen::Vector3d sum = Eigen::Vector3d::Zero();
          for (size_t i : members[o])
            sum += Eigen::Vector3d(radiance.pixels[3 * i], radiance.pixels[3 * i + 1],
                                   radiance.pixels[3 * i + 2]);
          out.Ke[o] = sum / double(members[o].size());
          f.why = "Ke estimated as the mean radiance of " + std::to_string(members[o].size()) +
                  " unsaturated pixels";
        }
      }
      f.Ke = out.Ke[o];
      continue;
    }
    if (held(o)) {
      f.model = "held";
      continue;
    }
    if (f.pixels + f.pixels_through_mirror < options.min_pixels) {
      f.model = "unobserved";
      f.reliable = false;
      f.why = std::to_string(f.pixels) + " usable pixels" +
              (mview ? " (" + std::to_string(f.pixels_through_mirror) + " through mirrors)" : std::string()) +
              ", fewer than " + std::to_string(options.min_pixels);
      continue;
    }
    fit[o] = true;
  }

  out.rho.assign(objects, Eigen::Vector3d::Constant(0.5));
  for (size_t o = 0; o < objects; ++o)
    if (held(o)) out.rho[o] = *constraints->held[o];
  auto fill_unobserved = [&] {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double area = 0;
    for (size_t o = 0; o < objects; ++o)
      if (fit[o]) sum += scene.objects[o].Area() * out.rho[o], area += scene.objects[o].Area();
    const Eigen::Vector3d mean = area > 0 ? Eigen::Vector3d(sum / area) : Eigen::Vector3d::Constant(0.5);
    for (size_t o = 0; o < objects; ++o)
      if (!fit[o] && !held(o)) out.rho[o] = mean;
  };
  fill_unobserved();
  // The unobserved objects fitted to the paper (exposure known).
  std::vector<size_t> unobserved;
  for (size_t o = 0; o < objects; ++o)
    if (out.objects[o].model == "unobserved") unobserved.push_back(o);
  // (The paper fixes one unknown: the unseen emitters' Ke when there are any.)
  const bool paper_fit = paper && !reference && !paper->pixels.empty() && paper->emission.empty() &&
                         !unobserved.empty() && ke_fit.empty();
  Eigen::Vector3d paper_step = Eigen::Vector3d::Zero();
  Eigen::Vector3i paper_fitted = Eigen::Vector3i::Zero();  // per channel: 1 once a step was taken
  auto fit_to_paper = [&]() {
    const Eigen::Vector3d shared = out.rho[unobserved[0]];
    const Eigen::Vector3d s = PaperScale(*paper, radiance, out.final.pixel_irradiance);
    Eigen::Vector3d delta;
    for (int c = 0; c < 3; ++c) delta[c] = shared[c] < 0.9 ? 0.05 : -0.05;
    std::vector<Eigen::Vector3d> probe = out.rho;
    for (size_t o : unobserved) probe[o] = shared + delta;
    out.final = ForwardResult();  // the next pass renders anew: not held beside the probe's render
    const Eigen::Vector3d s2 =
        PaperScale(*paper, radiance, Render(forward, probe, out.Ke, constraints).pixel_irradiance);
    ++out.solves;
    Eigen::Vector3d next = shared;
    for (int c = 0; c < 3; ++c) {
      const double slope = (s2[c] - s[c]) / delta[c];  // negative: more light, a smaller scale
      if (!(-slope > kPaperSensitivity) || !(s[c] > 0)) continue;
      double step = (1.0 - s[c]) / slope;
      if (step * paper_step[c] < 0) step *= 0.5;
      paper_step[c] = step;
      next[c] = std::clamp(shared[c] + step, 0.0, 0.95);
      paper_fitted[c] = 1;
    }
    for (size_t o : unobserved) out.rho[o] = next;
    return (next - shared).cwiseAbs().maxCoeff();
  };

  // The last render is released before the next is made: two at once were
  // the peak of recover's memory (issue 9).
  auto rerender = [&] {
    out.final = ForwardResult();
    out.final = Render(forward, out.rho, out.Ke, constraints);
    ++out.solves;
  };
  std::vector<Eigen::Vector3d> last_step(objects, Eigen::Vector3d::Zero());
  // kJoint: the unknowns (per channel), each fitted object's rd, then, when
  // fitted to the paper, the unobserved objects' shared rd; one derivative
  // group per unknown.
  std::vector<std::vector<int>> groups;
  for (size_t o = 0; o < objects; ++o)
    if (fit[o]) groups.push_back({int(o)});
  const int fitted_groups = int(groups.size());
  if (paper_fit) groups.emplace_back(unobserved.begin(), unobserved.end());
  IndirectDerivatives derivatives;
  double last_joint_move = 1;
  const PixelGeometry& g_camera = g;
  // Per object and channel: the least-squares sums of this pass (photo
  // radiance x S, S^2), and of the photo's part that scales with 1 / s.
  std::vector<Eigen::Vector3d> sum_ls(objects), sum_ss(objects), sum_ls_scaled(objects);
  std::vector<Eigen::Vector3f> hit_irradiance;
  // One Newton step on every least-squares condition at once (kJoint; see
  // DiffuseSolver). Per channel c and unknown k, with S = H / pi and L the
  // photo's radiance (photo / s with a reference):
  //   g_o = sum_p L_p S_p - rd_o sum_p S_p^2 (the mirrors' observations alike),
  //   dg_o/dx_k = sum_p (dL_p S_p + L_p dS_p) - [o = k] sum_p S_p^2 - 2 rd_o sum_p S_p dS_p,
  //   dL_p = -L_p ds / s,  ds = sum_q (v_q - 2 s P_q) a_q dS_q / sum_q P_q^2
  // over the reference's pixels q (P = a S + e: the scale couples the
  // channels); the paper's condition on the unobserved rd u:
  //   h = sum_q v_q P_q - sum_q P_q^2 (its scale photo / predicted is 1).
  // Returns the largest move, or -1 where the system has no solution.
  auto joint_step = [&]() -> double {
    const int m = int(groups.size()), N = 3 * m;
    // The derivatives anew after a large step only: a small step hardly
    // changes them, and Newton with the last ones (the chord method) still
    // converges, linearly at a rate about their change.
    if (derivatives.groups == 0 || last_joint_move > kJointRefresh) {
      derivatives = Derivatives(forward, out.rho, out.Ke, constraints, out.final, groups,
                                options.derivative_tolerance, &derivatives);
      out.derivative_solves += m;
      out.derivative_sweeps += derivatives.sweeps;
    }
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(N, N);
    Eigen::VectorXd cond = Eigen::VectorXd::Zero(N);
    const std::vector<Eigen::Vector3f>& H = out.final.pixel_irradiance;
    // The scale's derivatives.
    Eigen::VectorXd ds = Eigen::VectorXd::Zero(N);
    if (reference) {
      double pp = 0;
      for (size_t q = 0; q < reference->pixels.size(); ++q) {
        const size_t i = reference->pixels[q];
        for (int c = 0; c < 3; ++c) {
          const double P = reference->albedo[q] * H[i][c] / M_PI +
                           (reference->emission.empty() ? 0.0 : reference->emission[q][c]);
          pp += P * P;
        }
      }
      for (size_t q = 0; q < reference->pixels.size(); ++q) {
        const size_t i = reference->pixels[q];
        for (int k = 0; k < m; ++k) {
          const Eigen::Vector3d dS = derivatives.At(g_camera, i, k) / M_PI;
          for (int c = 0; c < 3; ++c) {
            const double P = reference->albedo[q] * H[i][c] / M_PI +
                             (reference->emission.empty() ? 0.0 : reference->emission[q][c]);
            ds[3 * k + c] += (photo.pixels[3 * i + c] - 2 * out.scale * P) * reference->albedo[q] * dS[c];
          }
        }
      }
      ds /= pp;
    }
    for (int r = 0; r < fitted_groups; ++r) {
      const size_t o = size_t(groups[r][0]);
      const Eigen::Vector3d rd = out.rho[o];
      for (int c = 0; c < 3; ++c) {
        cond[3 * r + c] = sum_ls[o][c] - rd[c] * sum_ss[o][c];
        J(3 * r + c, 3 * r + c) -= sum_ss[o][c];
        if (reference) J.row(3 * r + c) -= sum_ls_scaled[o][c] / out.scale * ds.transpose();
      }
      for (size_t i : members[o]) {
        const Eigen::Vector3d S = H[i].cast<double>() / M_PI;
        const Eigen::Vector3d L(radiance.pixels[3 * i], radiance.pixels[3 * i + 1],
                                radiance.pixels[3 * i + 2]);
        const Eigen::Vector3d w = L - 2 * rd.cwiseProduct(S);
        for (int k = 0; k < m; ++k) {
          const Eigen::Vector3d dS = derivatives.At(g_camera, i, k) / M_PI;
          for (int c = 0; c < 3; ++c) J(3 * r + c, 3 * k + c) += w[c] * dS[c];
        }
      }
      for (size_t u : mirrored[o]) {
        // seen = (L_m - rd_m S_m) / rs_m at the mirror's pixel, S at the hit.
        const auto [seen, S] = through(u, hit_irradiance);
        const size_t e = constraints->mirror_entries[u], i = mview->pixels[e];
        const Eigen::Vector3d w = seen - 2 * rd.cwiseProduct(S);
        const Eigen::Vector3d ratio = constraints->mirror_rd[u].cwiseQuotient(constraints->mirror_rs[u]);
        for (int k = 0; k < m; ++k) {
          const Eigen::Vector3d dSm = derivatives.At(g_camera, i, k) / M_PI;
          const Eigen::Vector3d dS = derivatives.At(mview->reflected, e, k) / M_PI;
          for (int c = 0; c < 3; ++c) J(3 * r + c, 3 * k + c) += w[c] * dS[c] - ratio[c] * dSm[c] * S[c];
        }
      }
      for (int c = 0; c < 3; ++c)
        if (!(sum_ss[o][c] > 0)) {  // no light on it: rd 0, as the iteration's
          J.row(3 * r + c).setZero();
          J(3 * r + c, 3 * r + c) = 1;
          cond[3 * r + c] = -rd[c];
        }
    }
    Eigen::Vector3i paper_free = Eigen::Vector3i::Zero();
    if (paper_fit) {
      const int r = fitted_groups;
      Eigen::VectorXd pp_row = Eigen::VectorXd::Zero(N);
      Eigen::Vector3d vp = Eigen::Vector3d::Zero(), pp = Eigen::Vector3d::Zero();
      for (size_t q = 0; q < paper->pixels.size(); ++q) {
        const size_t i = paper->pixels[q];
        const double a = paper->albedo[q];
        for (int c = 0; c < 3; ++c) {
          const double P = a * H[i][c] / M_PI, v = radiance.pixels[3 * i + c];
          vp[c] += v * P, pp[c] += P * P;
        }
      }
      const Eigen::Vector3d s = vp.cwiseQuotient(pp);
      for (size_t q = 0; q < paper->pixels.size(); ++q) {
        const size_t i = paper->pixels[q];
        const double a = paper->albedo[q];
        for (int k = 0; k < m; ++k) {
          const Eigen::Vector3d dS = derivatives.At(g_camera, i, k) / M_PI;
          for (int c = 0; c < 3; ++c) {
            const double P = a * H[i][c] / M_PI, v = radiance.pixels[3 * i + c];
            J(3 * r + c, 3 * k + c) += (v - 2 * P) * a * dS[c];
            // d(scale)/du: the iteration's sensitivity test.
            if (k == r) pp_row[3 * r + c] += (v - 2 * s[c] * P) * a * dS[c];
          }
        }
      }
      for (int c = 0; c < 3; ++c) {
        cond[3 * r + c] = vp[c] - pp[c];
        const double slope = pp[c] > 0 ? pp_row[3 * r + c] / pp[c] : 0.0;
        if (-slope > kPaperSensitivity && s[c] > 0) {
          paper_free[c] = 1;
          continue;
        }
        J.row(3 * r + c).setZero();  // the mean default kept
        J(3 * r + c, 3 * r + c) = 1;
        cond[3 * r + c] = 0;
      }
    }
    Eigen::VectorXd delta = J.colPivHouseholderQr().solve(-cond);
    if (!delta.allFinite() || (J * delta + cond).norm() > 1e-6 * std::max(cond.norm(), 1e-300)) return -1.0;
    // Unknowns the step takes past a bound (rd in [0, 1], the unobserved
    // one in [0, 0.95]) are held there and the others solved again (an
    // active set, once): a step computed for a move that cannot happen
    // moves the others wrongly.
    bool bounded = false;
    for (int r = 0; r < m; ++r)
      for (int c = 0; c < 3; ++c) {
        const bool shared = r == fitted_groups;
        if (shared && !paper_free[c]) continue;
        const double now = out.rho[size_t(shared ? unobserved[0] : groups[r][0])][c];
        const double to = std::clamp(now + delta[3 * r + c], 0.0, shared ? 0.95 : 1.0);
        if (to == now + delta[3 * r + c]) continue;
        J.row(3 * r + c).setZero();
        J(3 * r + c, 3 * r + c) = 1;
        cond[3 * r + c] = now - to;
        bounded = true;
      }
    if (bounded) {
      delta = J.colPivHouseholderQr().solve(-cond);
      if (!delta.allFinite()) return -1.0;
    }
    double moved = 0;
    for (int r = 0; r < fitted_groups; ++r) {
      const size_t o = size_t(groups[r][0]);
      const Eigen::Vector3d rd = (out.rho[o] + delta.segment<3>(3 * r)).cwiseMax(0.0).cwiseMin(1.0);
      moved = std::max(moved, (rd - out.rho[o]).cwiseAbs().maxCoeff());
      out.rho[o] = rd;
    }
    if (paper_fit) {
      const Eigen::Vector3d shared = out.rho[unobserved[0]];
      Eigen::Vector3d next = shared;
      for (int c = 0; c < 3; ++c)
        if (paper_free[c])
          next[c] = std::clamp(shared[c] + delta[3 * fitted_groups + c], 0.0, 0.95), paper_fitted[c] = 1;
      for (size_t o : unobserved) out.rho[o] = next;
      moved = std::max(moved, (next - shared).cwiseAbs().maxCoeff());
    }
    return moved;
  };
  for (out.iterations = 1; out.iterations <= options.max_iterations; ++out.iterations) {
    rerender();
    double moved = 0;
    if (!ke_fit.empty()) {
      // One scale for all unseen emitters (their ratio stays 1 : 1).
      const Eigen::Vector3d s = PaperScale(*paper, radiance, out.final.pixel_irradiance);
      if (!(s.minCoeff() > 0))
        throw std::runtime_error(
            "the tags' paper gives no scale for the unseen emitters' Ke (no light reaches it)");
      for (size_t o : ke_fit) out.Ke[o] = out.Ke[o].cwiseProduct(s);
      moved = (s - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff();
      rerender();
    }
    if (reference) {
      const double s = ReferenceScale(*reference, photo, out.final.pixel_irradiance, -1);
      if (!(s > 0))
        throw std::runtime_error(reference->source + " gives no photometric scale (no light reaches it)");
      out.scale = s;
      for (size_t i = 0; i < radiance.pixels.size(); ++i) radiance.pixels[i] = float(photo.pixels[i] / s);
    }
    ErrorSum total;
    if (mview) hit_irradiance = PixelIrradiance(mview->reflected, out.final.indirect_vertex, out.Ke);
    std::vector<double>& object_error = out.object_error_per_iteration.emplace_back(objects, -1.0);
    for (size_t o = 0; o < objects; ++o) {
      if (!fit[o]) continue;
      ErrorSum own;
      Eigen::Vector3d& ls = sum_ls[o];
      Eigen::Vector3d& ss = sum_ss[o];
      ls.setZero(), ss.setZero();
      for (size_t u : mirrored[o]) {
        const auto [seen, S] = through(u, hit_irradiance);
        ls += seen.cwiseProduct(S);
        ss += S.cwiseProduct(S);
      }
      // The part of ls that scales as 1 / s: the photo's radiance, through the mirrors too.
      Eigen::Vector3d& scaled = sum_ls_scaled[o];
      scaled.setZero();
      for (size_t u : mirrored[o]) {
        const auto [seen, S] = through(u, hit_irradiance);
        const size_t i = mview->pixels[constraints->mirror_entries[u]];
        const Eigen::Vector3d L(radiance.pixels[3 * i], radiance.pixels[3 * i + 1],
                                radiance.pixels[3 * i + 2]);
        scaled += (L.cwiseQuotient(constraints->mirror_rs[u])).cwiseProduct(S);
      }
      for (size_t i : members[o]) {
        const Eigen::Vector3d S = out.final.pixel_irradiance[i].cast<double>() / M_PI;
        for (int c = 0; c < 3; ++c) {
          ls[c] += radiance.pixels[3 * i + c] * S[c];
          scaled[c] += radiance.pixels[3 * i + c] * S[c];
          ss[c] += S[c] * S[c];
          own.difference += std::abs(radiance.pixels[3 * i + c] - out.rho[o][c] * S[c]);
          own.photo += radiance.pixels[3 * i + c];
        }
      }
      total.difference += own.difference, total.photo += own.photo;
      if (!members[o].empty()) object_error[o] = own.Value();
    }
    // The first pass is the iteration's in both (a start near the answer,
    // and the unobserved objects' mean after it).
    const bool joint = options.solver == DiffuseSolver::kJoint && out.iterations > 1;
    const double joint_moved = joint ? joint_step() : -1.0;
    last_joint_move = joint_moved;
    if (joint && joint_moved < 0) ++out.joint_fallbacks;
    if (joint_moved >= 0)
      moved = std::max(moved, joint_moved);
    else
      for (size_t o = 0; o < objects; ++o) {
        if (!fit[o]) continue;
        Eigen::Vector3d rd;
        for (int c = 0; c < 3; ++c) {
          const double target = sum_ss[o][c] > 0 ? std::clamp(sum_ls[o][c] / sum_ss[o][c], 0.0, 1.0) : 0.0;
          double step = target - out.rho[o][c];
          // An update that reverses the last one is oscillating (objects lit
          // mostly by each other feed back): take half the step.
          if (step * last_step[o][c] < 0) step *= 0.5;
          last_step[o][c] = step;
          rd[c] = out.rho[o][c] + step;
        }
        moved = std::max(moved, (rd - out.rho[o]).cwiseAbs().maxCoeff());
        out.rho[o] = rd;
      }
    out.error_per_iteration.push_back(total.Value());
    // The unobserved objects' default is the observed mean after the first
    // pass, then frozen (updated every pass it feeds back into the objects
    // lit mostly by them, a ceiling, and the loop oscillates), or from then
    // on fitted to the paper (kJoint: in the Newton step).
    if (out.iterations == 1)
      fill_unobserved();
    else if (paper_fit && joint_moved < 0)
      moved = std::max(moved, fit_to_paper());
    if (progress && !progress(double(out.iterations) / options.max_iterations)) throw Cancelled();
    if (moved <= options.tolerance) break;
  }
  out.iterations = std::min(out.iterations, options.max_iterations);
  if (paper_fit)
    for (size_t o : unobserved) {
      ObjectFit& f = out.objects[o];
      if (paper_fitted.minCoeff() == 0)
        f.why +=
            "; rd the observed objects' mean (their light hardly reaches the tags' paper, so the paper "
            "cannot "
            "fix it)";
      else if (out.rho[o].maxCoeff() >= 0.95 || out.rho[o].minCoeff() <= 0.0)
        f.why +=
            "; rd fitted to the tags' paper of known albedo, and at its bound: the paper asks for light the "
            "unobserved objects cannot give, so the forward model misses light elsewhere";
      else
        f.why +=
            "; rd fitted with the other unobserved objects so that the tags' paper of known albedo matches "
            "the photo";
    }
  for (size_t o : ke_fit) out.objects[o].Ke = out.Ke[o];
  // The final render with the final reflectances, and each object's figures.
  rerender();
  if (reference) {
    std::vector<int> tags = reference->tag;
    std::sort(tags.begin(), tags.end());
    tags.erase(std::unique(tags.begin(), tags.end()), tags.end());
    for (int t : tags)
      if (t >= 0)
        out.scale_per_tag.emplace_back(t, ReferenceScale(*reference, photo, out.final.pixel_irradiance, t));
  }
  for (size_t o = 0; o < objects; ++o) {
    ObjectFit& f = out.objects[o];
    f.rd = out.rho[o];
    ErrorSum e;
    Eigen::Vector3d residual2 = Eigen::Vector3d::Zero(), ss = Eigen::Vector3d::Zero();
    for (size_t i : members[o]) {
      const Eigen::Vector3d S = out.final.pixel_irradiance[i].cast<double>() / M_PI;
      for (int c = 0; c < 3; ++c) {
        const double measured = radiance.pixels[3 * i + c], synthetic = out.final.image.pixels[3 * i + c];
        e.difference += std::abs(measured - synthetic);
        e.photo += measured;
        residual2[c] += (measured - synthetic) * (measured - synthetic);
        ss[c] += S[c] * S[c];
      }
    }
    if (members[o].empty() && !mirrored[o].empty()) {
      // Seen only through mirrors: the error of the observations there.
      const auto irradiance = PixelIrradiance(mview->reflected, out.final.indirect_vertex, out.Ke);
      for (size_t u : mirrored[o]) {
        const auto [seen, S] = through(u, irradiance);
        const Eigen::Vector3d r = seen - out.rho[o].cwiseProduct(S);
        e.difference += r.cwiseAbs().sum();
        e.photo += seen.sum();
        residual2 += r.cwiseProduct(r);
        ss += S.cwiseProduct(S);
      }
    }
    f.error = e.Value();
    // Least-squares standard error: sigma / sqrt(sum S^2), sigma from the
    // residuals (pixels treated as independent, so a lower bound).
    const size_t n = members[o].empty() ? mirrored[o].size() : members[o].size();
    if (fit[o] && n > 1)
      for (int c = 0; c < 3; ++c)
        f.rd_stderr[c] = ss[c] > 0 ? std::sqrt(residual2[c] / (n - 1) / ss[c]) : 0.0;
  }
  return out;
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
