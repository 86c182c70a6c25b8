#include "core/inverse/rung_fit.h"

#include <algorithm>
#include <cmath>

#include "core/base/robust.h"
#include "core/inverse/inverse.h"
#include "core/inverse/specular.h"

namespace lumiere {

// A texel's rd; the map's mean where the texel is unknown or unseen.
Eigen::Vector3d TexelRd(const TextureMap& map, int texel) {
  if (texel < 0 || !map.rd[texel].allFinite()) return map.mean;
  return map.rd[texel];
}

// A glossy rung's own threshold: factor x max(noise, bias of its prediction).
// Its prediction rd S + rs (D + G) has two parts: rd S + rs G comes from the
// radiosity solution, whose error the paper measures (bias); rs D, the lamp
// through the lobe, is computed directly from the lamp (kLobeBias). So its
// bias is theirs weighted by each part's share of the photo's radiance. The
// noise: second differences, as a highlight's slope is not noise.
// D: the lobe's light from the lamp at each of d's pixels, for the rung's lobe.
double GlossyThreshold(const ObjectData& d, const ThresholdTerms& terms, const Rung& r,
                       const std::vector<Eigen::Vector3d>& D) {
  double radiosity = 0, lobe = 0, photo = 0;
  for (size_t j = 0; j < d.L.size(); ++j) {
    radiosity += (r.rd.cwiseProduct(d.S[j]) + r.rs.cwiseProduct(d.G[j])).cwiseAbs().sum();
    lobe += r.rs.cwiseProduct(D[j]).cwiseAbs().sum();
    photo += d.L[j].sum();
  }
  const double bias = photo > 0 ? (terms.bias * radiosity + kLobeBias * lobe) / photo : terms.bias;
  return terms.factor * std::max(terms.curved_noise, bias);
}

// The 99th percentile over d's entries of rs X / rd S (channels summed):
// how bright a specular term X is against the diffuse light where it is
// brightest.
double Peak(const ObjectData& d, const Eigen::Vector3d& rd, const Eigen::Vector3d& rs,
            const std::vector<Eigen::Vector3d>& X) {
  std::vector<double> ratio;
  ratio.reserve(d.L.size());
  for (size_t j = 0; j < d.L.size(); ++j) {
    const double r = rs.cwiseProduct(X[j]).sum() / std::max(rd.cwiseProduct(d.S[j]).sum(), 1e-12);
    if (std::isfinite(r)) ratio.push_back(r);  // a fit that did not finish may leave NaN
  }
  if (ratio.empty()) return 0;
  const auto at = ratio.begin() + std::ptrdiff_t(0.99 * double(ratio.size() - 1));
  std::nth_element(ratio.begin(), at, ratio.end());
  return *at;
}

// BIC with Laplace-distributed residuals (the spec's error is L1, and the
// residuals of a good rung have a few large ones at edges and highlights,
// which a Gaussian criterion would let decide): -2 ln L = 2 n ln(2 b) + 2 n
// with b = SAD / n, so up to a constant 2 n ln(SAD / n) + k ln n.
double Bic(double sad, size_t n, int k) {
  return 2.0 * double(n) * std::log(std::max(sad, 1e-300) / double(n)) + k * std::log(double(n));
}

// min sum (L - a X - b Y)^2 over a, b >= 0, a + b <= 1 (one channel): the
// interior least-squares solution when feasible, else the best on the
// boundary (a = 0, b = 0, a + b = 1).
std::pair<double, double> TwoTermFit(double xx, double xy, double yy, double lx, double ly, double ll) {
  auto rss = [&](double a, double b) {
    return ll - 2 * a * lx - 2 * b * ly + a * a * xx + 2 * a * b * xy + b * b * yy;
  };
  const double det = xx * yy - xy * xy;
  if (det > 1e-12 * std::max(1e-300, xx * yy)) {
    const double a = (lx * yy - ly * xy) / det, b = (ly * xx - lx * xy) / det;
    if (a >= 0 && b >= 0 && a + b <= 1) return {a, b};
  }
  std::vector<std::pair<double, double>> candidates = {{0.0, yy > 0 ? std::clamp(ly / yy, 0.0, 1.0) : 0.0},
                                                       {xx > 0 ? std::clamp(lx / xx, 0.0, 1.0) : 0.0, 0.0}};
  // a + b = 1: b = 1 - a, minimise over a in [0, 1].
  const double dxx = xx - 2 * xy + yy;
  if (dxx > 0) {
    const double a = std::clamp((lx - ly - xy + yy) / dxx, 0.0, 1.0);
    candidates.push_back({a, 1 - a});
  }
  return *std::min_element(candidates.begin(), candidates.end(), [&](const auto& p, const auto& q) {
    return rss(p.first, p.second) < rss(q.first, q.second);
  });
}

// The relative L1 error that image noise alone gives on an object's pixels:
// sigma per channel from the differences of horizontally neighbouring usable
// pixels of the object (1.4826 median |d| / sqrt 2, robust to its edges and
// shading gradients), E|n| = sigma sqrt(2 / pi), over the mean radiance.
//
// `curved_out`: the same from second differences L(i-1) - 2 L(i) + L(i+1)
// (variance 6 sigma^2), which cancel the shading's local slope: a highlight's
// steep gradient passes for noise in first differences (room_ladder's brushed
// plate: 0.0246 from them, 0.0017 from second differences; on its diffuse
// objects the two agree within 5-19%). The glossy rungs' thresholds use it
// (GlossyThreshold).
double NoiseError(const Image& radiance, const std::vector<size_t>& members,
                  const std::vector<int>& member_of, int object, int width, double* sigma_out,
                  double* curved_out) {
  // Floats: the differences of float pixels are floats, and the median
  // picks one of them, so nothing is lost to half the buffer.
  std::vector<float> d[3], d2[3];
  for (int c = 0; c < 3; ++c) d[c].reserve(members.size()), d2[c].reserve(members.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (size_t i : members) {
    mean += PixelRgb(radiance, i);
    if ((i + 1) % width == 0 || member_of[i + 1] != object) continue;
    for (int c = 0; c < 3; ++c)
      d[c].push_back(std::abs(radiance.pixels[3 * (i + 1) + c] - radiance.pixels[3 * i + c]));
    if (i % width == 0 || member_of[i - 1] != object) continue;
    for (int c = 0; c < 3; ++c)
      d2[c].push_back(std::abs(radiance.pixels[3 * (i + 1) + c] - 2 * radiance.pixels[3 * i + c] +
                               radiance.pixels[3 * (i - 1) + c]));
  }
  if (members.empty() || d[0].size() < 16) return 0;
  mean /= double(members.size());
  double sigma = 0, sigma2 = 0;
  for (int c = 0; c < 3; ++c)
    sigma += MadSigma(&d[c], std::sqrt(2.0)), sigma2 += MadSigma(&d2[c], std::sqrt(6.0));
  if (sigma_out) *sigma_out = sigma / 3;
  if (curved_out)
    *curved_out = mean.sum() > 0 && d2[0].size() >= 16 ? sigma2 * std::sqrt(2 / M_PI) / mean.sum() : 0.0;
  return mean.sum() > 0 ? sigma * std::sqrt(2 / M_PI) / mean.sum() : 0.0;
}

// The photo and predictors for the view's entries of each object.
std::vector<ObjectData> Gather(const ForwardModel& forward, const SpecularView& view,
                               const DiffuseRecovery& diffuse, size_t objects,
                               const std::vector<std::optional<TextureFrame>>& frames) {
  const Rigid3d world_from_cam = forward.cam_from_world().Inverse();
  const Mesh& mesh = forward.system().mesh();
  const auto R = ReflectedRadiance(forward, view, diffuse.final, diffuse.rho, diffuse.Ke);
  const PixelGeometry& g = forward.pixels();
  const size_t slots = g.emitters.size();
  std::vector<ObjectData> data(objects);
  for (size_t k = 0; k < view.pixels.size(); ++k) {
    const int o = view.object[k];
    if (o < 0 || view.normal[k].isZero()) continue;
    const size_t i = view.pixels[k];
    const Eigen::Vector3d H = diffuse.final.pixel_irradiance[i].cast<double>();
    Eigen::Vector3d direct = Eigen::Vector3d::Zero();
    for (size_t e = 0; e < slots; ++e)
      direct += M_PI * double(g.g[i * slots + e]) * diffuse.Ke[g.emitters[e]];
    ObjectData& d = data[o];
    d.entries.push_back(k);
    d.L.push_back(PixelRgb(diffuse.radiance, i));
    d.S.push_back(H / M_PI);
    d.R.push_back(R[k]);
    d.G.push_back((H - direct).cwiseMax(0.0) / M_PI);
    // Its texel: the pixel centre's ray on the plane of the element it sees.
    int texel = -1;
    if (frames[o] && g.element[i] >= 0) {
      const Element& e = mesh.elements[g.element[i]];
      const auto ray = forward.camera().Unproject({double(i % g.width), double(i / g.width)});
      if (ray) {
        const Eigen::Vector3d dir = world_from_cam.R * *ray;
        const double den = dir.dot(e.normal);
        if (std::abs(den) > 1e-12) {
          const Eigen::Vector3d p =
              world_from_cam.t + (e.centroid - world_from_cam.t).dot(e.normal) / den * dir;
          if (const auto uv = frames[o]->Uv(p)) texel = frames[o]->Texel(*uv);
        }
      }
    }
    d.texel.push_back(texel);
    const int seen = view.reflected.object[k];
    d.known.push_back(
        seen < 0 || forward.tracer().Emits(seen) ||
        (diffuse.objects[seen].role == ObjectRole::kDiffuse &&
         (diffuse.objects[seen].pixels > 0 || diffuse.objects[seen].pixels_through_mirror > 0)));
  }
  return data;
}

// A rung's prediction at entry k of `view` (its S, R, G and texel given).
Eigen::Vector3d Predict(const Rung& r, const SpecularView& view, size_t k, const Eigen::Vector3d& S,
                        const Eigen::Vector3d& R, const Eigen::Vector3d& G,
                        const std::vector<Eigen::Vector3d>& Ke, int texel) {
  switch (r.kind) {
    case RungKind::kIsotropic:
      return r.rd.cwiseProduct(S) +
             r.rs.cwiseProduct(GlossyDirect(view, k, Ke, r.alpha, r.alpha, view.normal[k].unitOrthogonal()) +
                               G);
    case RungKind::kAnisotropic:
      return r.rd.cwiseProduct(S) +
             r.rs.cwiseProduct(GlossyDirect(view, k, Ke, r.alpha, r.alpha_y, r.direction) + G);
    case RungKind::kTextured:
      return TexelRd(*r.texture, texel).cwiseProduct(S);
    case RungKind::kDiffuse:
    case RungKind::kPerfectMirror:
    case RungKind::kImperfectMirror:
    case RungKind::kDiffuseSpecular:
      break;
  }
  return r.rd.cwiseProduct(S) + r.rs.cwiseProduct(R);
}

}  // namespace lumiere
