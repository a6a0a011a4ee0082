// Floating bodies with answers in closed form: boxes (wall-sided: GZ = sin t (GM + BM tan^2 t
// / 2) until the deck edge dips) and a sphere (B always below the centre).
#include "sfcarve/geometry/hydrostatics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sfcarve/geometry/body.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Hydrostatics, CutOfABoxIsTheBoxBelowThePlane) {
  const TriMesh box = testing::makeBox({0, 0, 0}, {40, 20, 10});
  const PlaneCut c = cutBelow(box, Eigen::Vector3d::UnitZ(), 4.0);
  EXPECT_NEAR(c.below.v, 40 * 20 * 4, 1e-9);
  EXPECT_NEAR((c.below.centreOfMass() - Eigen::Vector3d(20, 10, 2)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(c.area_mm2, 800.0, 1e-9);
  EXPECT_NEAR((c.centroid - Eigen::Vector3d(20, 10, 4)).norm(), 0.0, 1e-9);
  // The least second moment is about the long axis (x): L B^3 / 12.
  EXPECT_NEAR(c.least_second_mm4, 40.0 * 20 * 20 * 20 / 12, 1e-6);
  EXPECT_NEAR(std::abs(c.least_axis.x()), 1.0, 1e-12);
  // A tilted plane through the centre halves the volume.
  const Eigen::Vector3d n = Eigen::Vector3d(1, 1, 2).normalized();
  const PlaneCut t = cutBelow(box, n, n.dot(Eigen::Vector3d(20, 10, 5)));
  EXPECT_NEAR(t.below.v, 40 * 20 * 10 / 2.0, 1e-6);
}

TEST(Hydrostatics, BoxFloatsAtItsDraftWithTheClosedFormGm) {
  const double L = 60, B = 20, H = 12;
  const TriMesh box = testing::makeBox({0, 0, 0}, {L, B, H});
  // Material: a box of half the density's draft, i.e. the whole box at density 0.5.
  FloatOptions o;
  o.density_g_cm3 = 0.5;
  o.fluid_density_g_cm3 = 1.0;
  o.heel_step_deg = 5.0;
  const FloatFigures f = floatFigures(box, meshMoments(box), o);
  const double T = H * 0.5;
  ASSERT_TRUE(f.floats);
  EXPECT_NEAR(f.draft_mm, T, 1e-7);
  EXPECT_NEAR(f.mass_g, 0.5 * L * B * H * 1e-3, 1e-9);
  EXPECT_NEAR(f.buoyancy.z(), T / 2, 1e-7);
  EXPECT_NEAR(f.heel_offset_mm, 0.0, 1e-7);
  const double bm = B * B / (12 * T);  // I / V = (L B^3 / 12) / (L B T)
  const double gm = bm - (H / 2 - T / 2);
  EXPECT_NEAR(f.gm_mm, gm, 1e-6);
  EXPECT_NEAR(std::abs(f.weakest_axis.x()), 1.0, 1e-9);
  // Wall-sided formula while neither the deck edge nor the bilge leaves: tan t < (H - T) /
  // (B / 2) = 0.6, i.e. up to about 30 degrees.
  for (size_t k = 1; k < f.heel_deg.size() && f.heel_deg[k] <= 30.0; ++k) {
    const double t = f.heel_deg[k] * kPi / 180;
    const double expect = std::sin(t) * (gm + 0.5 * bm * std::tan(t) * std::tan(t));
    EXPECT_NEAR(f.gz_plus_mm[k], expect, 1e-5) << f.heel_deg[k];
    EXPECT_NEAR(f.gz_minus_mm[k], expect, 1e-5) << f.heel_deg[k];
  }
}

TEST(Hydrostatics, TallBoxIsUnstableAndASinkingBodyDoesNotFloat) {
  // A narrow tall box of uniform density 0.5: BM = B^2 / (12 T) < BG: GM < 0, GZ < 0 at once.
  const TriMesh tall = testing::makeBox({0, 0, 0}, {10, 10, 40});
  FloatOptions o;
  o.density_g_cm3 = 0.5;
  const FloatFigures f = floatFigures(tall, meshMoments(tall), o);
  ASSERT_TRUE(f.floats);
  EXPECT_LT(f.gm_mm, 0.0);
  EXPECT_LT(f.gz_plus_mm[1], 0.0);
  ASSERT_TRUE(f.vanishing_deg.has_value());
  EXPECT_EQ(*f.vanishing_deg, 0.0);
  o.density_g_cm3 = 1.24;  // solid PLA sinks
  EXPECT_FALSE(floatFigures(tall, meshMoments(tall), o).floats);
}

TEST(Hydrostatics, SphereHasBBelowTheCentreAtEveryHeel) {
  const TriMesh ball = testing::makeIcosphere(10.0, 4, Eigen::Vector3d(0, 0, 10));
  // The material's centre of mass 3 mm below the centre: a weighted ball, GZ = 3 sin t.
  Moments m = meshMoments(ball);
  const double v = m.v;
  m.p = v * Eigen::Vector3d(0, 0, 7);
  FloatOptions o;
  o.density_g_cm3 = 0.5;
  o.heel_step_deg = 15.0;
  const FloatFigures f = floatFigures(ball, m, o);
  for (size_t k = 1; k < f.heel_deg.size(); ++k) {
    const double t = f.heel_deg[k] * kPi / 180;
    EXPECT_NEAR(f.gz_plus_mm[k], 3.0 * std::sin(t), 0.05) << f.heel_deg[k];
  }
  EXPECT_FALSE(f.vanishing_deg.has_value());
}

TEST(Hydrostatics, OuterEnvelopeDropsVoidShells) {
  TriMesh m = testing::makeBox({0, 0, 0}, {20, 20, 20});
  m.append(testing::makeBox({5, 5, 5}, {15, 15, 15}), /*flip=*/true);
  const TriMesh env = outerEnvelope(m);
  EXPECT_NEAR(meshMoments(env).v, 8000.0, 1e-9);
  EXPECT_NEAR(meshMoments(m).v, 8000.0 - 1000.0, 1e-9);
}

}  // namespace
}  // namespace sfcarve
