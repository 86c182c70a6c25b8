#include "core/inverse/texture.h"

#include <gtest/gtest.h>

namespace lumiere {
namespace {

// A trapezoid (not a parallelogram): the bilinear map and its inverse agree.
TextureFrame Trapezoid() {
  TextureFrame f;
  f.quad = true;
  f.corners = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(1.5, 1, 0.2),
               Eigen::Vector3d(0.5, 1, 0.2)};
  f.width = 4, f.height = 2;
  return f;
}

TEST(Texture, QuadCornersAndInteriorPointsMapToTheirUv) {
  const TextureFrame f = Trapezoid();
  const Eigen::Vector2d expected[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (int c = 0; c < 4; ++c) {
    const auto uv = f.Uv(f.corners[c]);
    ASSERT_TRUE(uv);
    EXPECT_NEAR((*uv - expected[c]).norm(), 0, 1e-9) << c;
  }
  for (double u : {0.1, 0.5, 0.93})
    for (double v : {0.2, 0.5, 0.77}) {
      const Eigen::Vector3d p = (1 - u) * (1 - v) * f.corners[0] + u * (1 - v) * f.corners[1] +
                                u * v * f.corners[2] + (1 - u) * v * f.corners[3];
      const auto uv = f.Uv(p);
      ASSERT_TRUE(uv);
      EXPECT_NEAR(uv->x(), u, 1e-9);
      EXPECT_NEAR(uv->y(), v, 1e-9);
    }
  EXPECT_FALSE(f.Uv(Eigen::Vector3d(3, 0.5, 0.1)));  // off the quad
}

// The spec's orientation: the first row is v = 1 (the top), columns along u.
TEST(Texture, FirstRowIsTheTop) {
  const TextureFrame f = Trapezoid();
  EXPECT_EQ(f.Texel({0.01, 0.99}), 0);
  EXPECT_EQ(f.Texel({0.99, 0.99}), 3);
  EXPECT_EQ(f.Texel({0.01, 0.01}), 4);
  EXPECT_EQ(f.Texel({1.0, 0.0}), 7);
}

TEST(Texture, TexturedTrianglesInterpolateTheirCoordinates) {
  TextureFrame f;
  f.width = f.height = 8;
  f.triangles.push_back({Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 0, 1), Eigen::Vector3d(0, 1, 1)});
  f.triangle_uv.push_back({Eigen::Vector2d(0.2, 0.2), Eigen::Vector2d(0.6, 0.2), Eigen::Vector2d(0.2, 0.8)});
  const auto uv = f.Uv(Eigen::Vector3d(0.25, 0.5, 1));
  ASSERT_TRUE(uv);
  EXPECT_NEAR(uv->x(), 0.3, 1e-12);
  EXPECT_NEAR(uv->y(), 0.5, 1e-12);
  EXPECT_FALSE(f.Uv(Eigen::Vector3d(0.8, 0.8, 1)));
}

// Per texel, the least-squares rd of its pixels; texels without one are NaN
// and left out of the mean.
TEST(Texture, TexelRdIsTheLeastSquaresReflectanceOfItsPixels) {
  TextureFrame f;
  f.width = 2, f.height = 1;
  const std::vector<int> texel = {0, 0, 0, -1};
  const Eigen::Vector3d rd(0.3, 0.5, 0.7);
  const std::vector<Eigen::Vector3d> S = {Eigen::Vector3d::Constant(1), Eigen::Vector3d::Constant(2),
                                          Eigen::Vector3d::Constant(3), Eigen::Vector3d::Constant(1)};
  std::vector<Eigen::Vector3d> L;
  for (const auto& s : S) L.push_back(rd.cwiseProduct(s));
  L[1] += Eigen::Vector3d::Constant(0.01);  // a little noise on one pixel
  const TextureMap m = FitTexture(f, texel, L, S);
  EXPECT_EQ(m.seen, 1);
  EXPECT_EQ(m.count[0], 3);
  EXPECT_EQ(m.count[1], 0);
  EXPECT_FALSE(m.rd[1].allFinite());
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(m.rd[0][c], rd[c] + 0.02 / 14, 1e-12);
  EXPECT_NEAR((m.mean - m.rd[0]).norm(), 0, 1e-12);
}

}  // namespace
}  // namespace lumiere
