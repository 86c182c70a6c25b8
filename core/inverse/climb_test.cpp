// The ladder's climb of one object fed synthetic data with a known answer:
// a planar patch seen by a camera, one square lamp reflected in it, and the
// photo made from each rung's own model (plus 0.5% noise). The climb must
// stop at the rung that made it, with its parameters, and must not climb
// above diffuse where nothing above explains more.
#include "core/inverse/climb.h"

#include <gtest/gtest.h>

#include <random>

#include "core/inverse/ward_fit.h"

namespace lumiere {
namespace {

constexpr int kSide = 40;  // kSide^2 pixels on a 2 x 2 m patch in the plane z = 0

// The patch, the camera at (0, -2, 1.5) and a 0.5 m square lamp at (0, 2,
// 1.5) facing down (object 1, Ke 10): its highlight lies near the patch's
// centre. S (the diffuse predictor) and R (the mirror direction's radiance)
// are drawn at random, G (the lobe's indirect light) is constant.
struct Patch {
  SpecularView view;
  ObjectData data;
  std::vector<Eigen::Vector3d> Ke = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(10)};

  Patch() {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> s(0.2, 0.6), r(0.1, 1.0);
    const Eigen::Vector3d camera(0, -2, 1.5), lamp(0, 2, 1.5);
    view.reflected.emitters = {1};
    view.offset = {0};
    for (int y = 0; y < kSide; ++y)
      for (int x = 0; x < kSide; ++x) {
        const Eigen::Vector3d p(-1 + 2.0 * (x + 0.5) / kSide, -1 + 2.0 * (y + 0.5) / kSide, 0);
        const size_t k = view.pixels.size();
        view.pixels.push_back(k);
        view.object.push_back(0);
        view.view.push_back((camera - p).normalized());
        view.normal.push_back(Eigen::Vector3d::UnitZ());
        // 4 x 4 samples of the lamp: cos(theta) d omega = cos A cos' / r^2.
        for (int i = 0; i < 4; ++i)
          for (int j = 0; j < 4; ++j) {
            const Eigen::Vector3d q =
                lamp + Eigen::Vector3d(-0.25 + 0.125 * (i + 0.5), -0.25 + 0.125 * (j + 0.5), 0);
            const Eigen::Vector3d l = q - p;
            const double r2 = l.squaredNorm(), cos_surface = l.z() / std::sqrt(r2), cos_lamp = cos_surface;
            view.sample_direction.push_back(l.normalized().cast<float>());
            view.sample_slot.push_back(0);
            view.sample_weight.push_back(float(cos_surface * cos_lamp * (0.25 / 16) / r2));
          }
        view.offset.push_back(int(view.sample_direction.size()));
        data.entries.push_back(k);
        data.S.push_back(Eigen::Vector3d(s(rng), s(rng), s(rng)));
        data.R.push_back(Eigen::Vector3d(r(rng), r(rng), r(rng)));
        data.G.push_back(Eigen::Vector3d::Constant(0.05));
        data.known.push_back(1);
        data.texel.push_back(-1);
      }
  }

  // The photo from radiances `L` (one per pixel), with Gaussian noise of
  // `noise_sigma` relative to the radiance (0.5% by default).
  template <typename Radiance>
  void Photograph(Radiance L, double noise_sigma = 0.005) {
    std::mt19937 rng(11);
    std::normal_distribution<double> noise(0, noise_sigma);
    data.L.clear();
    for (size_t j = 0; j < data.entries.size(); ++j) {
      const Eigen::Vector3d clean = L(j);
      data.L.push_back(clean + clean.cwiseProduct(Eigen::Vector3d(noise(rng), noise(rng), noise(rng))));
    }
  }

  // The photo of diffuse + mirror: kRd S + rs R.
  void PhotographDiffuseSpecular(const Eigen::Vector3d& rs);

  // The climb from a diffuse rung of rd `rd_diffuse`, under the object's
  // threshold 0.03; the glossy rungs' own come from bias 0.005 and factor 4.7.
  LadderObject Climb(const Eigen::Vector3d& rd_diffuse, LadderObject* into = nullptr) const {
    LadderObject local;
    LadderObject& out = into ? *into : local;
    out.threshold = 0.03;
    ThresholdTerms terms;
    terms.factor = 4.7, terms.bias = 0.005, terms.curved_noise = 0.001;
    ClimbLadder(view, data, Ke, rd_diffuse, 0.005 * 0.3, terms, 64, nullptr, "no texture frame", &out);
    return out;
  }
};

const Eigen::Vector3d kRd(0.3, 0.4, 0.5);

void Patch::PhotographDiffuseSpecular(const Eigen::Vector3d& rs) {
  Photograph(
      [&](size_t j) { return Eigen::Vector3d(kRd.cwiseProduct(data.S[j]) + rs.cwiseProduct(data.R[j])); });
}

TEST(Climb, APerfectMirrorStopsAtThePerfectMirror) {
  Patch patch;
  patch.Photograph([&](size_t j) { return patch.data.R[j]; });
  const LadderObject lo = patch.Climb(kRd);
  ASSERT_TRUE(lo.confirmed);
  EXPECT_EQ(lo.Chosen()->kind, RungKind::kPerfectMirror);
  EXPECT_EQ(lo.rungs.size(), 2u);  // diffuse, then the mirror
}

TEST(Climb, AnImperfectMirrorFindsItsReflectance) {
  Patch patch;
  const Eigen::Vector3d rs(0.7, 0.6, 0.5);
  patch.Photograph([&](size_t j) { return Eigen::Vector3d(rs.cwiseProduct(patch.data.R[j])); });
  const LadderObject lo = patch.Climb(kRd);
  ASSERT_TRUE(lo.confirmed);
  ASSERT_EQ(lo.Chosen()->kind, RungKind::kImperfectMirror);
  EXPECT_LT((lo.Chosen()->rs - rs).cwiseAbs().maxCoeff(), 0.005);
  EXPECT_EQ(NameOf(lo.Chosen()->kind).model, MaterialModel::kSpecular);
  EXPECT_EQ(NameOf(lo.Chosen()->kind).variant, "imperfect");
}

TEST(Climb, DiffusePlusMirrorFindsBothTerms) {
  Patch patch;
  const Eigen::Vector3d rs(0.2, 0.25, 0.3);
  patch.PhotographDiffuseSpecular(rs);
  const LadderObject lo = patch.Climb(kRd);
  ASSERT_TRUE(lo.confirmed);
  ASSERT_EQ(lo.Chosen()->kind, RungKind::kDiffuseSpecular);
  EXPECT_LT((lo.Chosen()->rd - kRd).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_LT((lo.Chosen()->rs - rs).cwiseAbs().maxCoeff(), 0.01);
}

TEST(Climb, AGlossyPatchFindsItsLobe) {
  Patch patch;
  const Eigen::Vector3d rs = Eigen::Vector3d::Constant(0.08);
  const double alpha = 0.1;
  patch.Photograph([&](size_t j) {
    const Eigen::Vector3d D = GlossyDirect(patch.view, j, patch.Ke, alpha, alpha, Eigen::Vector3d::UnitX());
    return Eigen::Vector3d(kRd.cwiseProduct(patch.data.S[j]) + rs.cwiseProduct(D + patch.data.G[j]));
  });
  const LadderObject lo = patch.Climb(kRd);
  ASSERT_TRUE(lo.confirmed) << lo.rungs.back().error;
  const Rung& r = *lo.Chosen();
  ASSERT_EQ(r.kind, RungKind::kIsotropic);
  EXPECT_NEAR(r.alpha, alpha, 0.005);
  EXPECT_LT((r.rs - rs).cwiseAbs().maxCoeff(), 0.005);
  EXPECT_LT((r.rd - kRd).cwiseAbs().maxCoeff(), 0.01);
  EXPECT_GT(r.alpha_stderr, 0);
  EXPECT_GT(r.threshold, 0);  // the glossy rung's own
  // The rungs below it were tried and failed, in ladder order.
  ASSERT_EQ(lo.rungs.size(), 5u);
  for (size_t i = 0; i + 1 < lo.rungs.size(); ++i) EXPECT_EQ(int(lo.rungs[i].kind), int(i)) << i;
}

TEST(Climb, ADiffusePatchStaysDiffuse) {
  Patch patch;
  patch.Photograph([&](size_t j) { return Eigen::Vector3d(kRd.cwiseProduct(patch.data.S[j])); });
  const LadderObject lo = patch.Climb(kRd);
  // Nothing above diffuse explains more than its extra parameters buy on
  // noise: the diffuse rung kept, unconfirmed (the ladder is climbed only
  // by objects over their threshold, or overturned by a mirror), the higher
  // rungs' reasons said.
  EXPECT_FALSE(lo.confirmed);
  EXPECT_EQ(lo.Chosen()->kind, RungKind::kDiffuse);
  EXPECT_NE(lo.untested.find("anisotropic rung was not tried"), std::string::npos) << lo.untested;
  EXPECT_NE(lo.untested.find("no texture frame"), std::string::npos) << lo.untested;
  EXPECT_EQ(lo.Tried(RungKind::kAnisotropic), nullptr);
}

// The same, climbed because a mirror explained a sample of it better: its
// diffuse error within the threshold, nothing plausible above it, so
// diffuse is confirmed (the climb does not spoil it).
TEST(Climb, AnOverturnedDiffusePatchIsConfirmed) {
  Patch patch;
  patch.Photograph([&](size_t j) { return Eigen::Vector3d(kRd.cwiseProduct(patch.data.S[j])); });
  LadderObject lo;
  lo.overturned = "a mirror explained a sample better";
  patch.Climb(kRd, &lo);
  ASSERT_LE(lo.rungs[0].error, lo.threshold);
  EXPECT_EQ(lo.Chosen()->kind, RungKind::kDiffuse);
  EXPECT_TRUE(lo.confirmed);
}

// A mirror term coloured as no metal is (rs 0.3 in red, 0.02 elsewhere: a
// red reflection on a blue-green surface is what a poster's pattern looks
// like to the mirror rungs): set aside, whatever its fit, and said so.
TEST(Climb, AColouredMirrorTermIsSetAside) {
  Patch patch;
  const Eigen::Vector3d rs(0.3, 0.02, 0.02);
  patch.PhotographDiffuseSpecular(rs);
  const LadderObject lo = patch.Climb(kRd);
  const Rung* both = lo.Tried(RungKind::kDiffuseSpecular);
  ASSERT_NE(both, nullptr);
  EXPECT_LT(both->error, lo.threshold);  // it fits: only its colour rules it out
  EXPECT_NE(lo.Chosen()->kind, RungKind::kDiffuseSpecular);
  EXPECT_NE(lo.untested.find("unlike grey's or any metal's"), std::string::npos) << lo.untested;
}

// A diffuse photo and a diffuse rung whose rd (the recovery's) is off by
// 10%: diffuse + mirror refits rd and wins on error with rs at 0, but its
// BIC is weighed against rd refitted the same way, and rs 0 is no specular
// term: it is not kept.
TEST(Climb, ARefittedRdIsNotAMirrorTerm) {
  Patch patch;
  patch.Photograph([&](size_t j) { return Eigen::Vector3d(kRd.cwiseProduct(patch.data.S[j])); });
  const LadderObject lo = patch.Climb(0.9 * kRd);
  const Rung* both = lo.Tried(RungKind::kDiffuseSpecular);
  ASSERT_NE(both, nullptr);
  EXPECT_LT(both->error, lo.rungs[0].error);
  EXPECT_GT(both->bic, lo.rungs[0].bic);  // the refitted diffuse's BIC
  EXPECT_NE(lo.Chosen()->kind, RungKind::kDiffuseSpecular);
}

// A glossy patch under 5% noise: no rung gets under its threshold, the Ward
// rungs explain most of the diffuse rung's error, so the anisotropic rung is
// tried (its direction search leaves its curve) and the textured one is not.
// Climbed again, as a later round does, the reasons are that climb's alone.
TEST(Climb, AReClimbStartsFresh) {
  Patch patch;
  const Eigen::Vector3d rs = Eigen::Vector3d::Constant(0.08);
  patch.Photograph(
      [&](size_t j) {
        const Eigen::Vector3d D = GlossyDirect(patch.view, j, patch.Ke, 0.1, 0.1, Eigen::Vector3d::UnitX());
        return Eigen::Vector3d(kRd.cwiseProduct(patch.data.S[j]) + rs.cwiseProduct(D + patch.data.G[j]));
      },
      0.05);
  LadderObject lo = patch.Climb(kRd);
  ThresholdTerms terms;
  terms.factor = 4.7, terms.bias = 0.005, terms.curved_noise = 0.001;
  ClimbLadder(patch.view, patch.data, patch.Ke, kRd, 0.05 * 0.3, terms, 64, nullptr, "no texture frame", &lo);
  EXPECT_FALSE(lo.confirmed);
  const Rung* anisotropic = lo.Tried(RungKind::kAnisotropic);
  ASSERT_NE(anisotropic, nullptr);
  EXPECT_EQ(anisotropic->angle_curve.size(), 24u);  // every 7.5 degrees over -90..90
  EXPECT_GT(anisotropic->alpha_y_stderr, 0);
  EXPECT_EQ(lo.Tried(RungKind::kTextured), nullptr);
  const std::string reason = "which would take the reflection for a texture";
  const size_t first = lo.untested.find(reason);
  ASSERT_NE(first, std::string::npos) << lo.untested;
  EXPECT_EQ(lo.untested.find(reason, first + 1), std::string::npos) << lo.untested;
}

// The photo of a lamp's highlight through an isotropic lobe, without the
// room's light through it: kRd S + rs D(alpha).
void PhotographLobe(Patch* patch, const Eigen::Vector3d& rs, double alpha) {
  patch->Photograph([&](size_t j) {
    const Eigen::Vector3d D = GlossyDirect(patch->view, j, patch->Ke, alpha, alpha, Eigen::Vector3d::UnitX());
    return Eigen::Vector3d(kRd.cwiseProduct(patch->data.S[j]) + rs.cwiseProduct(D));
  });
}

// The lobe check (FindLobe) on such a photo, expected to find that lobe
// (alpha one of its grid's) and its rs.
LobeEvidence ExpectLobe(Patch* patch, const Eigen::Vector3d& rs, double alpha) {
  PhotographLobe(patch, rs, alpha);
  const LobeEvidence lobe = FindLobe(patch->view, patch->data, patch->Ke);
  EXPECT_TRUE(lobe.found);
  EXPECT_EQ(lobe.alpha, alpha);
  EXPECT_LT((lobe.rs - rs).cwiseAbs().maxCoeff(), 0.01);
  return lobe;
}

TEST(FindLobe, FindsAHighlight) {
  Patch patch;
  ExpectLobe(&patch, Eigen::Vector3d::Constant(0.1), 0.1);
}

// A rough lobe lights most of the patch: diffuse takes much of it into rd
// (0.065 here), and the shift is what it took in (the lobe's own rd within
// 0.002 of the truth).
TEST(FindLobe, ARoughLobeMovesDiffusesRd) {
  Patch patch;
  const LobeEvidence lobe = ExpectLobe(&patch, Eigen::Vector3d::Constant(0.3), 0.4);
  const Eigen::Vector3d rd = FitDiffuse(patch.data);
  EXPECT_GT((rd - kRd).cwiseAbs().maxCoeff(), 0.05);
  EXPECT_NEAR(lobe.rd_shift, (rd - kRd).cwiseAbs().maxCoeff(), 0.002);
}

TEST(FindLobe, FindsNoneOnADiffusePatch) {
  Patch patch;
  patch.Photograph([&](size_t j) { return Eigen::Vector3d(kRd.cwiseProduct(patch.data.S[j])); });
  EXPECT_FALSE(FindLobe(patch.view, patch.data, patch.Ke).found);
}

// A coloured lobe (rs in one channel only) is no lobe: set aside as
// Implausible sets aside a climb's rung.
TEST(FindLobe, SetsAsideAColouredLobe) {
  Patch patch;
  PhotographLobe(&patch, Eigen::Vector3d(0.1, 0, 0), 0.1);
  EXPECT_FALSE(FindLobe(patch.view, patch.data, patch.Ke).found);
}

TEST(Bic, PenalisesParametersThatBuyNothing) {
  // The same residuals with more parameters score worse; a fit that halves
  // the residuals beats three more parameters on 1,000 channels.
  EXPECT_LT(Bic(10.0, 1000, 3), Bic(10.0, 1000, 6));
  EXPECT_LT(Bic(5.0, 1000, 6), Bic(10.0, 1000, 3));
}

}  // namespace
}  // namespace lumiere
