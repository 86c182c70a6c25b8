#include "core/inverse/texture.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

namespace lumiere {

namespace {

// Barycentric coordinates of p's projection on the triangle's plane.
Eigen::Vector3d Barycentric(const std::array<Eigen::Vector3d, 3>& t, const Eigen::Vector3d& p) {
  const Eigen::Vector3d e1 = t[1] - t[0], e2 = t[2] - t[0], q = p - t[0];
  const double a = e1.dot(e1), b = e1.dot(e2), c = e2.dot(e2), d = q.dot(e1), e = q.dot(e2);
  const double det = a * c - b * b;
  if (!(std::abs(det) > 0)) return Eigen::Vector3d::Constant(-1);
  const double v = (c * d - b * e) / det, w = (a * e - b * d) / det;
  return {1 - v - w, v, w};
}

}  // namespace

std::optional<Eigen::Vector2d> TextureFrame::Uv(const Eigen::Vector3d& point) const {
  constexpr double kSlack = 1e-6;
  if (quad) {
    // Inverse of the bilinear map p(u, v) = (1-u)(1-v) A + u(1-v) B + uv C +
    // (1-u) v D, by Gauss-Newton from the parallelogram's affine answer.
    const Eigen::Vector3d& A = corners[0];
    const Eigen::Vector3d& B = corners[1];
    const Eigen::Vector3d& C = corners[2];
    const Eigen::Vector3d& D = corners[3];
    Eigen::Vector2d uv(0.5, 0.5);
    for (int it = 0; it < 8; ++it) {
      const double u = uv.x(), v = uv.y();
      const Eigen::Vector3d p = (1 - u) * (1 - v) * A + u * (1 - v) * B + u * v * C + (1 - u) * v * D;
      Eigen::Matrix<double, 3, 2> J;
      J.col(0) = (1 - v) * (B - A) + v * (C - D);
      J.col(1) = (1 - u) * (D - A) + u * (C - B);
      const Eigen::Vector2d step = (J.transpose() * J).ldlt().solve(J.transpose() * (point - p));
      uv += step;
      if (step.norm() < 1e-12) break;
    }
    if (!uv.allFinite() || uv.minCoeff() < -kSlack || uv.maxCoeff() > 1 + kSlack) return std::nullopt;
    return uv.cwiseMax(0.0).cwiseMin(1.0).eval();
  }
  for (size_t t = 0; t < triangles.size(); ++t) {
    const Eigen::Vector3d b = Barycentric(triangles[t], point);
    if (b.minCoeff() < -kSlack) continue;
    return Eigen::Vector2d(b[0] * triangle_uv[t][0] + b[1] * triangle_uv[t][1] + b[2] * triangle_uv[t][2]);
  }
  return std::nullopt;
}

int TextureFrame::Texel(const Eigen::Vector2d& uv) const {
  const int col = std::clamp(int(std::floor(uv.x() * width)), 0, width - 1);
  const int row = std::clamp(int(std::floor((1 - uv.y()) * height)), 0, height - 1);
  return row * width + col;
}

std::optional<TextureFrame> MakeTextureFrame(const Scene& scene, int object, const Camera& camera,
                                             const Rigid3d& cam_from_world, size_t pixels, std::string* why) {
  const Object& o = scene.objects[object];
  TextureFrame f;
  f.object = object;
  bool all_uv = !o.polygons.empty();
  for (const Polygon& p : o.polygons) all_uv = all_uv && p.HasTexcoords();
  auto sides = [](double a, double b) {
    return std::clamp(int(std::lround(std::max(a, b) / kPixelsPerTexel)), 1, kMaxTexels);
  };
  if (all_uv) {
    double uv_area = 0;
    for (const Polygon& p : o.polygons)
      for (size_t k = 1; k + 1 < p.position.size(); ++k) {
        const int a = 0, b = int(k), c = int(k + 1);
        f.triangles.push_back(
            {scene.positions[p.position[a]], scene.positions[p.position[b]], scene.positions[p.position[c]]});
        const std::array<Eigen::Vector2d, 3> uv = {
            scene.texcoords[p.texcoord[a]], scene.texcoords[p.texcoord[b]], scene.texcoords[p.texcoord[c]]};
        f.triangle_uv.push_back(uv);
        const Eigen::Vector2d e1 = uv[1] - uv[0], e2 = uv[2] - uv[0];
        uv_area += 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
      }
    if (!(uv_area > 0)) {
      if (why) *why = "its texture coordinates cover no area";
      return std::nullopt;
    }
    // Square texels of about kPixelsPerTexel pixels a side over the map.
    const double side = std::sqrt(double(pixels) / std::min(uv_area, 1.0));
    f.width = f.height = sides(side, 0);
    return f;
  }
  if (o.polygons.size() != 1 || o.polygons[0].position.size() != 4 || !o.polygons[0].planar) {
    if (why)
      *why =
          "it has no texture coordinates and is not a single planar quadrilateral, so it cannot be unwarped";
    return std::nullopt;
  }
  f.quad = true;
  std::array<Eigen::Vector2d, 4> projected;
  for (int c = 0; c < 4; ++c) {
    f.corners[c] = scene.positions[o.polygons[0].position[c]];
    const auto p = camera.Project(cam_from_world.R * f.corners[c] + cam_from_world.t);
    if (!p) {
      if (why) *why = "a corner is behind the camera, so its projected size is unknown";
      return std::nullopt;
    }
    projected[c] = *p;
  }
  f.width = sides((projected[1] - projected[0]).norm(), (projected[2] - projected[3]).norm());
  f.height = sides((projected[3] - projected[0]).norm(), (projected[2] - projected[1]).norm());
  return f;
}

TextureMap FitTexture(const TextureFrame& frame, const std::vector<int>& texel,
                      const std::vector<Eigen::Vector3d>& L, const std::vector<Eigen::Vector3d>& S) {
  TextureMap m;
  m.width = frame.width, m.height = frame.height;
  const size_t n = size_t(m.width) * m.height;
  std::vector<Eigen::Vector3d> ls(n, Eigen::Vector3d::Zero()), ss(n, Eigen::Vector3d::Zero());
  m.count.assign(n, 0);
  for (size_t j = 0; j < texel.size(); ++j) {
    if (texel[j] < 0) continue;
    ls[texel[j]] += L[j].cwiseProduct(S[j]);
    ss[texel[j]] += S[j].cwiseProduct(S[j]);
    ++m.count[texel[j]];
  }
  m.rd.assign(n, Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  for (size_t t = 0; t < n; ++t) {
    if (m.count[t] == 0 || !(ss[t].minCoeff() > 0)) continue;
    m.rd[t] = ls[t].cwiseQuotient(ss[t]).cwiseMax(0.0).cwiseMin(1.0);
    m.mean += m.rd[t];
    ++m.seen;
  }
  if (m.seen > 0) m.mean /= m.seen;
  return m;
}

}  // namespace lumiere
