// The float goal: its Jacobian against finite differences, its waterline table against the
// exact waterline of the mesh, and its check.
#include "sfcarve/goals/float.h"

#include <gtest/gtest.h>

#include <random>

#include "sfcarve/geometry/body.h"
#include "sfcarve/geometry/hydrostatics.h"
#include "sfcarve/lattice/integrals.h"
#include "test_jacobian.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

// The mesh of the lattice box origin + A([lo, hi]) (a sheared parallelepiped), outward.
TriMesh latticeBoxMesh(const LatticeGeometry& g, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi) {
  TriMesh m;
  for (int b = 0; b < 8; ++b)
    m.vertices.push_back(g.toWorld(Eigen::Vector3d((b & 1) ? hi.x() : lo.x(),
                                                   (b & 2) ? hi.y() : lo.y(),
                                                   (b & 4) ? hi.z() : lo.z())));
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  if (g.A.determinant() < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

struct Problem {
  LatticeGeometry geom;
  std::vector<Ijk> cells;
  TriMesh outer;
  Moments body;
  std::vector<double> tau;
};

Problem makeProblem(unsigned seed) {
  Problem pr;
  pr.geom = LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(15.0, -8.0, 3.0));
  const int n = 3;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) pr.cells.push_back(Ijk(i, j, k));
  const Eigen::Vector3d lo(-1.0, -1.5, -1.0), hi(n + 2.0, n + 1.0, n + 1.5);
  pr.outer = latticeBoxMesh(pr.geom, lo, hi);
  pr.body = boxMoments(pr.geom, lo, hi);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(0.05, 0.45);
  for (size_t i = 0; i < pr.cells.size(); ++i) pr.tau.push_back(d(rng));
  return pr;
}

// J against central differences; every residual of `active` has a non-zero row.
void checkJacobian(double density, double gm_min, const std::vector<int>& active) {
  const Problem pr = makeProblem(7);
  auto obj = std::make_shared<FloatObjective>(std::make_shared<TriMesh>(pr.outer), density, 1.0,
                                              gm_min);
  const UniformTauObjective u(obj, pr.geom, pr.body, pr.cells);
  const testing::JacobianPair j = testing::jacobians(u, pr.tau);
  ASSERT_FALSE(::testing::Test::HasFailure());
  const Eigen::MatrixXd& jac = j.analytic;
  const Eigen::MatrixXd& fd = j.central;
  const double scale = jac.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0.0);
  EXPECT_LT((jac - fd).cwiseAbs().maxCoeff(), 1e-5 * scale) << "J:\n"
                                                            << jac.leftCols(4) << "\nFD:\n"
                                                            << fd.leftCols(4);
  for (int k : active) EXPECT_GT(jac.row(k).cwiseAbs().maxCoeff(), 0.0) << "row " << k;
}

TEST(Float, JacobianMatchesFiniteDifferenceAfloat) {
  // Density 0.6: afloat at mid height; a large required GM keeps the stability term active.
  checkJacobian(0.6, 100.0, {0, 1, 2});
}

TEST(Float, JacobianMatchesFiniteDifferenceSunk) {
  // Density 1.1: the displaced volume exceeds the envelope's, the waterline sits at the top.
  checkJacobian(1.1, 0.0, {0, 1, 3});
}

// The table's waterline, B and GM against the exact ones of the mesh (hydrostatics.h).
TEST(Float, TableMatchesTheExactWaterline) {
  const TriMesh ball = testing::makeIcosphere(12.0, 3, Eigen::Vector3d(2.0, -3.0, 12.0));
  const Moments body = meshMoments(ball);
  const FloatObjective obj(std::make_shared<TriMesh>(ball), 0.7, 1.0, 0.0);
  for (double frac : {0.05, 0.3, 0.5, 0.8, 0.97}) {
    const double v = body.v * frac / 0.7;  // displaced = frac of the envelope
    const Eigen::Vector3d g(2.0, -3.0, 10.0);
    const FloatObjective::State s = obj.state(v, g);
    const Waterline w = floatAt(ball, Eigen::Vector3d::UnitZ(), 0.7 * v);
    ASSERT_FALSE(s.sunk);
    EXPECT_NEAR(s.h, w.d, 1e-4) << frac;
    EXPECT_NEAR((s.b - w.cut.below.centreOfMass()).norm(), 0.0, 1e-4) << frac;
    EXPECT_NEAR(s.a, w.cut.area_mm2, 1e-3 * w.cut.area_mm2) << frac;
    EXPECT_NEAR(s.i_wl, w.cut.least_second_mm4, 2e-3 * w.cut.least_second_mm4) << frac;
  }
  EXPECT_TRUE(obj.state(body.v * 1.01 / 0.7, Eigen::Vector3d::Zero()).sunk);
}

TEST(Float, CheckNamesTheMissedFigure) {
  const TriMesh tall = testing::makeBox({0, 0, 0}, {10, 10, 40});
  FloatOptions o;
  o.density_g_cm3 = 0.5;
  const FloatFigures unstable = floatFigures(tall, meshMoments(tall), o);
  GoalCheck c = checkFloat(unstable, 0.1, 0.5);
  EXPECT_FALSE(c.reached);
  EXPECT_NE(c.message.find("metacentric height"), std::string::npos) << c.message;
  EXPECT_NE(c.message.find("righting arm"), std::string::npos) << c.message;
  const TriMesh flat = testing::makeBox({0, 0, 0}, {60, 40, 10});
  const FloatFigures stable = floatFigures(flat, meshMoments(flat), o);
  EXPECT_TRUE(checkFloat(stable, 0.1, 0.5).reached) << checkFloat(stable, 0.1, 0.5).message;
  o.density_g_cm3 = 1.24;
  c = checkFloat(floatFigures(flat, meshMoments(flat), o), 0.1, 0.5);
  EXPECT_FALSE(c.reached);
  EXPECT_NE(c.message.find("sinks"), std::string::npos) << c.message;
  // Off-centre mass: heeled.
  Moments m = meshMoments(flat);
  m.p += m.v * Eigen::Vector3d(1.0, 0.0, 0.0);
  o.density_g_cm3 = 0.5;
  c = checkFloat(floatFigures(flat, m, o), 0.1, 0.5);
  EXPECT_FALSE(c.reached);
  EXPECT_NE(c.message.find("beside the centre of buoyancy"), std::string::npos) << c.message;
}

TEST(Float, GoalOptionsValidation) {
  std::string why;
  EXPECT_TRUE(FloatGoal().IsValid(&why)) << why;
  FloatGoal::Options o;
  o.fluid_density_g_cm3 = 0.0;
  EXPECT_FALSE(FloatGoal(o).IsValid(&why));
  EXPECT_NE(why.find("FloatOptions::fluid_density_g_cm3"), std::string::npos) << why;
  o = FloatGoal::Options();
  o.min_gm_mm = -1.0;
  EXPECT_FALSE(FloatGoal(o).IsValid(&why));
  EXPECT_NE(why.find("FloatGoal::min_gm_mm"), std::string::npos) << why;
}

}  // namespace
}  // namespace sfcarve
