#include "sfcarve/goals/objective.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <random>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/core/mesh.h"
#include "sfcarve/goals/spin.h"
#include "sfcarve/goals/stand.h"
#include "sfcarve/goals/yoyo.h"
#include "test_jacobian.h"

namespace sfcarve {
namespace {

double relErr(const Moments& a, const Moments& b) {
  const double ev = std::abs(a.v - b.v) / std::max(std::abs(b.v), 1e-300);
  const double ep = (a.p - b.p).norm() / std::max(b.p.norm(), 1e-300);
  const double epp = (a.pp - b.pp).norm() / std::max(b.pp.norm(), 1e-300);
  return std::max(ev, std::max(ep, epp));
}

// The mesh of the lattice box o + A([lo,hi]): 8 corners, 12 triangles, outward when det A > 0.
TriMesh boxMesh(const LatticeGeometry& g, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriMesh m;
  for (int b = 0; b < 8; ++b) {
    const Eigen::Vector3d u((b & 1) ? hi.x() : lo.x(), (b & 2) ? hi.y() : lo.y(),
                            (b & 4) ? hi.z() : lo.z());
    m.vertices.push_back(g.toWorld(u));
  }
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

// Integrals check that needs sfcarve_body (see integrals_test.cc): the divergence-theorem
// moments of the 12-triangle mesh of a lattice box equal the closed form.
TEST(IntegralsVsBody, BodyMeshOfBoxEqualsBoxMoments) {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> d(-2.0, 2.0), lo_d(-5.0, 5.0), w_d(0.05, 3.0);
  for (int trial = 0; trial < 10; ++trial) {
    LatticeGeometry g = LatticeGeometry::make(1.7, 30.0, Eigen::Vector3d(4, -2, 1));
    if (trial > 0) {  // random A of either orientation
      do {
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) g.A(r, c) = d(rng);
      } while (std::abs(g.A.determinant()) < 0.3);
      g.Ainv = g.A.inverse();
      g.origin = Eigen::Vector3d(d(rng), d(rng), d(rng)) * 10.0;
    }
    Eigen::Vector3d lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = lo_d(rng);
      hi[k] = lo[k] + w_d(rng);
    }
    const Moments fromMesh = meshMoments(boxMesh(g, lo, hi));
    const Moments closed = boxMoments(g, lo, hi);
    EXPECT_GT(fromMesh.v, 0.0);
    EXPECT_LT(relErr(fromMesh, closed), 1e-9) << "trial " << trial;
  }
}

// A small random problem: an n^3 block of cells inside a larger lattice-box body.
struct Problem {
  LatticeGeometry geom;
  std::vector<Ijk> cells;
  Moments body;
  std::vector<double> tau;
};

Problem makeProblem(int n, unsigned seed) {
  Problem pr;
  pr.geom = LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(15.0, -8.0, 3.0));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) pr.cells.push_back(Ijk(i, j, k));
  // Body: a box larger than the cells, off-centre so the com is not symmetric.
  pr.body = boxMoments(pr.geom, Eigen::Vector3d(-1.0, -1.5, -1.0),
                       Eigen::Vector3d(n + 2.0, n + 1.0, n + 1.5));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(0.05, 0.45);
  for (size_t i = 0; i < pr.cells.size(); ++i) pr.tau.push_back(d(rng));
  return pr;
}

std::shared_ptr<const StandObjective> standSpec() {
  return std::make_shared<StandObjective>(Eigen::Vector2d(16.0, -6.5));
}

std::shared_ptr<const SpinObjective> spinSpec() {
  return std::make_shared<SpinObjective>("spin", Eigen::Vector3d(16.0, -7.0, 2.0), 2,
                                         SpinWeights{1.3, 0.7, 2.1});
}

// Yo-yo about world x (axis 0) or y (axis 1).
std::shared_ptr<const SpinObjective> yoyoSpec(int axis) {
  return std::make_shared<SpinObjective>("yoyo", Eigen::Vector3d(15.5, -6.0, 4.0), axis,
                                         SpinWeights{0.9, 1.6, 2.7});
}

// Moments of the carved object computed independently through integrals.
Moments carved(const Problem& pr, const std::vector<double>& tau) {
  Moments m = pr.body;
  for (size_t i = 0; i < pr.cells.size(); ++i) m -= hollowBoxMoments(pr.geom, pr.cells[i], tau[i]);
  return m;
}

void checkAgainstMoments(const ObjectivePtr& spec) {
  const Problem pr = makeProblem(3, 11);
  const UniformTauObjective obj(spec, pr.geom, pr.body, pr.cells);
  ASSERT_EQ(obj.numResiduals(), spec->numResiduals());
  Eigen::VectorXd r(obj.numResiduals());
  ASSERT_TRUE(obj.Evaluate(pr.tau.data(), r.data(), nullptr));
  const Eigen::VectorXd ref = residualsFromMoments(carved(pr, pr.tau), *spec);
  EXPECT_LT((r - ref).norm(), 1e-9 * std::max(1.0, ref.norm()))
      << r.transpose() << " vs " << ref.transpose();
  EXPECT_LT(relErr(obj.moments(pr.tau.data()), carved(pr, pr.tau)), 1e-11);
}

// More cells than one summation block: the blocked sums agree with the serial ones (to
// rounding) and do not depend on the thread count (bit for bit).
TEST(Objectives, BlockedSumsAreThreadIndependent) {
  const Problem pr = makeProblem(22, 3);  // 10,648 cells: 3 blocks
  ASSERT_GT(pr.cells.size(), 2 * UniformTauObjective::kEvalBlock);
  for (const ObjectivePtr& spec : {ObjectivePtr(standSpec()), ObjectivePtr(spinSpec())}) {
    UniformTauObjective obj(spec, pr.geom, pr.body, pr.cells);
    const int m = obj.numResiduals();
    const size_t n = obj.numCells();
    std::vector<double> r1(m), r2(m), rs(m), j1(m * n), j2(m * n), js(m * n);
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
      ASSERT_TRUE(obj.Evaluate(pr.tau.data(), r1.data(), j1.data()));
    }
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
      ASSERT_TRUE(obj.Evaluate(pr.tau.data(), r2.data(), j2.data()));
    }
    EXPECT_EQ(r1, r2);
    EXPECT_EQ(j1, j2);
    obj.setSumBlock(0);
    ASSERT_TRUE(obj.Evaluate(pr.tau.data(), rs.data(), js.data()));
    for (int k = 0; k < m; ++k) EXPECT_NEAR(r1[k], rs[k], 1e-10 * std::max(1.0, std::abs(rs[k])));
    double jmax = 0.0, jdiff = 0.0;
    for (size_t i = 0; i < js.size(); ++i) {
      jmax = std::max(jmax, std::abs(js[i]));
      jdiff = std::max(jdiff, std::abs(js[i] - j1[i]));
    }
    EXPECT_LT(jdiff, 1e-10 * jmax);
  }
}

// The Ceres layout with parameter blocks of several cells: tau[b][j] is cell b * B + j, the
// Jacobian block b row major (k x size_b). Same residuals as the contiguous layout (bit for
// bit: the same sums), and every Jacobian entry in its place; blocks with a null Jacobian
// pointer are left alone.
TEST(Objectives, CeresBlockLayoutMatchesContiguous) {
  const Problem pr = makeProblem(5, 7);  // 125 cells: the last block is short for B = 8, 16
  for (const ObjectivePtr& spec : {ObjectivePtr(standSpec()), ObjectivePtr(spinSpec())}) {
    UniformTauObjective obj(spec, pr.geom, pr.body, pr.cells);
    obj.setSumBlock(0);
    const size_t k = size_t(obj.numResiduals()), n = obj.numCells();
    std::vector<double> r(k), jc(k * n);
    ASSERT_TRUE(obj.Evaluate(pr.tau.data(), r.data(), jc.data()));
    for (size_t bc : {size_t(1), size_t(8), size_t(16), size_t(125), size_t(200)}) {
      const size_t nb = (n + bc - 1) / bc;
      std::vector<const double*> tau(nb);
      std::vector<std::vector<double>> jb(nb);
      std::vector<double*> jp(nb);
      for (size_t b = 0; b < nb; ++b) {
        tau[b] = &pr.tau[b * bc];
        jb[b].assign(k * std::min(bc, n - b * bc), -7.0);
        jp[b] = b == 1 ? nullptr : jb[b].data();  // block 1: no Jacobian wanted
      }
      std::vector<double> rb(k);
      ASSERT_TRUE(obj.Evaluate(tau.data(), bc, rb.data(), jp.data())) << bc;
      EXPECT_EQ(rb, r) << bc;
      for (size_t b = 0; b < nb; ++b) {
        const size_t size_b = std::min(bc, n - b * bc);
        for (size_t j = 0; j < size_b; ++j)
          for (size_t q = 0; q < k; ++q) {
            const double got = jb[b][q * size_b + j];
            if (b == 1)
              EXPECT_EQ(got, -7.0);
            else
              EXPECT_EQ(got, jc[(b * bc + j) * k + q]) << "B " << bc << " cell " << b * bc + j;
          }
      }
      std::vector<double> rn(k);
      ASSERT_TRUE(obj.Evaluate(tau.data(), bc, rn.data(), nullptr));
      EXPECT_EQ(rn, r);
    }
  }
}

TEST(Objectives, StandResidualsMatchMoments) { checkAgainstMoments(standSpec()); }
TEST(Objectives, SpinResidualsMatchMoments) { checkAgainstMoments(spinSpec()); }
TEST(Objectives, YoyoResidualsMatchMoments) {
  checkAgainstMoments(yoyoSpec(0));
  checkAgainstMoments(yoyoSpec(1));
}

void checkJacobian(const ObjectivePtr& spec) {
  const Problem pr = makeProblem(3, 5);
  const UniformTauObjective obj(spec, pr.geom, pr.body, pr.cells);
  const int m = obj.numResiduals();
  const size_t n = obj.numCells();
  const testing::JacobianPair j = testing::jacobians(obj, pr.tau);
  ASSERT_FALSE(::testing::Test::HasFailure());
  const Eigen::MatrixXd& jac = j.analytic;
  const Eigen::MatrixXd& fd = j.central;
  const Eigen::VectorXd& r = j.residuals;
  const double scale = jac.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 0.0);
  EXPECT_LT((jac - fd).cwiseAbs().maxCoeff(), 1e-6 * scale) << "max |J| " << scale << "\nJ:\n"
                                                            << jac.leftCols(4) << "\nFD:\n"
                                                            << fd.leftCols(4);
  // Every residual depends on tau (no row is identically zero by construction).
  for (int k = 0; k < m; ++k) EXPECT_GT(jac.row(k).cwiseAbs().maxCoeff(), 0.0) << "row " << k;

  // Ceres layout with one cell per block: per-cell pointers, some Jacobian blocks not requested.
  std::vector<const double*> tp(n);
  std::vector<std::vector<double>> jb(n, std::vector<double>(m, -12345.0));
  std::vector<double*> jp(n);
  for (size_t i = 0; i < n; ++i) {
    tp[i] = &pr.tau[i];
    jp[i] = (i % 3 == 1) ? nullptr : jb[i].data();
  }
  Eigen::VectorXd r2(m);
  ASSERT_TRUE(obj.Evaluate(tp.data(), 1, r2.data(), jp.data()));
  EXPECT_EQ((r2 - r).cwiseAbs().maxCoeff(), 0.0);
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < m; ++k) {
      if (i % 3 == 1) {
        EXPECT_EQ(jb[i][k], -12345.0);
      } else {
        EXPECT_EQ(jb[i][k], jac(k, i));
      }
    }
  }
  Eigen::VectorXd r3(m);
  ASSERT_TRUE(obj.Evaluate(tp.data(), 1, r3.data(), nullptr));
  EXPECT_EQ((r3 - r).cwiseAbs().maxCoeff(), 0.0);
}

TEST(Objectives, StandJacobianMatchesFiniteDifference) { checkJacobian(standSpec()); }
TEST(Objectives, SpinJacobianMatchesFiniteDifference) { checkJacobian(spinSpec()); }
TEST(Objectives, YoyoXJacobianMatchesFiniteDifference) { checkJacobian(yoyoSpec(0)); }
TEST(Objectives, YoyoYJacobianMatchesFiniteDifference) { checkJacobian(yoyoSpec(1)); }

TEST(Objectives, StandJacobianIsZeroForSolidCells) {
  const Problem pr = makeProblem(2, 3);
  const UniformTauObjective obj(standSpec(), pr.geom, pr.body, pr.cells);
  std::vector<double> tau(obj.numCells(), 0.5);
  Eigen::VectorXd r(2);
  Eigen::MatrixXd jac(2, obj.numCells());
  ASSERT_TRUE(obj.Evaluate(tau.data(), r.data(), jac.data()));
  EXPECT_EQ(jac.cwiseAbs().maxCoeff(), 0.0);  // d/dtau (1-2tau)^3 = 0 at tau = 1/2
  const Eigen::Vector3d c = pr.body.centreOfMass();
  EXPECT_NEAR(r[0], c.x() - 16.0, 1e-9);
  EXPECT_NEAR(r[1], c.y() + 6.5, 1e-9);
}

TEST(Objectives, SpinEnergyIsWeightedSumOfPaperTerms) {
  const Problem pr = makeProblem(3, 9);
  const Moments m = carved(pr, pr.tau);
  const auto spec = spinSpec();
  const SpinWeights& w = spec->weights();
  // Independent: principal moments of the xy block (eigen-solve), com, axis terms.
  const Eigen::Matrix3d inertia = m.inertia();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(inertia.topLeftCorner<2, 2>());
  const double ic = inertia(2, 2);
  const double e_spin = (es.eigenvalues().squaredNorm()) / (ic * ic);
  const Eigen::Vector3d c = m.centreOfMass();
  const double e_com =
      std::pow(c.x() - spec->spinPoint().x(), 2) + std::pow(c.y() - spec->spinPoint().y(), 2);
  const double e_axis = (std::pow(inertia(0, 2), 2) + std::pow(inertia(1, 2), 2)) / (ic * ic);
  const double expect = 0.5 * (w.w_spin * e_spin + w.w_com * e_com + w.w_axis * e_axis);
  EXPECT_NEAR(energy(m, *spec), expect, 1e-10 * expect);
}

// Yo-yo: the spin terms with the axes permuted, written out per axis.
TEST(Objectives, YoyoEnergyIsWeightedSumOfPermutedTerms) {
  const Problem pr = makeProblem(3, 13);
  const Moments m = carved(pr, pr.tau);
  const Eigen::Matrix3d I = m.inertia();
  const Eigen::Vector3d c = m.centreOfMass();
  for (int axis : {0, 1}) {
    const auto spec = yoyoSpec(axis);
    const SpinWeights& w = spec->weights();
    const Eigen::Vector3d d = c - spec->spinPoint();
    double e_spin, e_com, e_axis;
    if (axis == 0) {  // about x: the (y, z) block, com offset in y and z
      e_spin = (I(1, 1) * I(1, 1) + I(2, 2) * I(2, 2) + 2 * I(1, 2) * I(1, 2)) / (I(0, 0) * I(0, 0));
      e_com = d.y() * d.y() + d.z() * d.z();
      e_axis = (I(0, 1) * I(0, 1) + I(0, 2) * I(0, 2)) / (I(0, 0) * I(0, 0));
    } else {  // about y: the (z, x) block, com offset in z and x
      e_spin = (I(2, 2) * I(2, 2) + I(0, 0) * I(0, 0) + 2 * I(0, 2) * I(0, 2)) / (I(1, 1) * I(1, 1));
      e_com = d.z() * d.z() + d.x() * d.x();
      e_axis = (I(1, 0) * I(1, 0) + I(1, 2) * I(1, 2)) / (I(1, 1) * I(1, 1));
    }
    const double expect = 0.5 * (w.w_spin * e_spin + w.w_com * e_com + w.w_axis * e_axis);
    EXPECT_NEAR(energy(m, *spec), expect, 1e-10 * expect) << "axis " << axis;
  }
}

// Moments with volume v, centre of mass c (world mm) and inertia tensor I about c.
Moments momentsWithInertia(double v, const Eigen::Vector3d& c, const Eigen::Matrix3d& I) {
  // I = tr(C) Id - C  =>  tr(I) = 2 tr(C)  =>  C = tr(I) / 2 Id - I.
  const Eigen::Matrix3d central = 0.5 * I.trace() * Eigen::Matrix3d::Identity() - I;
  Moments m;
  m.v = v;
  m.p = v * c;
  m.pp = central + m.p * m.p.transpose() / v;
  return m;
}

Eigen::Matrix3d randomRotation(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized().toRotationMatrix();
}

// The identity behind the closed form: for the symmetric 2x2 block B of I across the spin axis
// a, I_bb^2 + I_cc^2 + 2 I_bc^2 = ||B||_F^2 = lambda_1^2 + lambda_2^2 (B's eigenvalues), so
// E_spin = (I_bb^2 + I_cc^2 + 2 I_bc^2) / I_aa^2 = (lambda_1^2 + lambda_2^2) / I_aa^2, and when
// the spin axis is a principal axis the lambdas are the other two principal moments. Checked on
// random inertia tensors two independent ways: (1) rotating about the spin axis by the angle
// that diagonalises B (atan2 form) and summing the squared diagonal; (2) I = R diag(m) R^T
// with R a random rotation about the spin axis, where E_spin must be (m_b^2 + m_c^2) / m_a^2.
TEST(Objectives, SpinClosedFormEqualsEigenForm) {
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    // Random principal moments satisfying the triangle inequality of a real body.
    Eigen::Vector3d pm;
    do {
      pm = Eigen::Vector3d(0.2 + u(rng), 0.2 + u(rng), 0.2 + u(rng)) * 1e6;
    } while (pm[0] > pm[1] + pm[2] || pm[1] > pm[0] + pm[2] || pm[2] > pm[0] + pm[1]);
    const Eigen::Matrix3d R = randomRotation(rng);
    const Eigen::Matrix3d I = R * pm.asDiagonal() * R.transpose();
    const Eigen::Vector3d c(u(rng) * 10, u(rng) * 10, u(rng) * 10);
    const Moments m = momentsWithInertia(5000.0, c, I);
    for (int axis = 0; axis < 3; ++axis) {
      const SpinObjective spec(axis == 2 ? "spin" : "yoyo", c, axis, SpinWeights{1.0, 0.0, 0.0});
      const Eigen::VectorXd r = residualsFromMoments(m, spec);
      const double closed = r.head<3>().squaredNorm();
      // (1) Rotate about the spin axis so that the block across it is diagonal.
      const int b = (axis + 1) % 3, cc = (axis + 2) % 3;
      const double theta = 0.5 * std::atan2(2.0 * I(b, cc), I(b, b) - I(cc, cc));
      Eigen::Vector3d ax = Eigen::Vector3d::Zero();
      ax[axis] = 1.0;
      const Eigen::Matrix3d Q = Eigen::AngleAxisd(theta, ax).toRotationMatrix();
      const Eigen::Matrix3d J = Q.transpose() * I * Q;
      ASSERT_NEAR(J(b, cc), 0.0, 1e-9 * pm.maxCoeff()) << "not diagonalised";
      const double rotated = (J(b, b) * J(b, b) + J(cc, cc) * J(cc, cc)) / (I(axis, axis) * I(axis, axis));
      EXPECT_NEAR(closed, rotated, 1e-12 * rotated) << "trial " << trial << " axis " << axis;
      // ... and the eigenvalues of the block, by Eigen.
      Eigen::Matrix2d B;
      B << I(b, b), I(b, cc), I(cc, b), I(cc, cc);
      const Eigen::Vector2d lam = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(B).eigenvalues();
      EXPECT_NEAR(closed, lam.squaredNorm() / (I(axis, axis) * I(axis, axis)), 1e-12 * closed);
      // (2) The spin axis a principal axis: I = Rz diag(pm) Rz^T.
      const Eigen::Matrix3d Rz = Eigen::AngleAxisd(2 * M_PI * u(rng), ax).toRotationMatrix();
      const Eigen::Matrix3d P = Rz * pm.asDiagonal() * Rz.transpose();
      const Eigen::VectorXd rp = residualsFromMoments(momentsWithInertia(5000.0, c, P), spec);
      const double expect = (pm[b] * pm[b] + pm[cc] * pm[cc]) / (pm[axis] * pm[axis]);
      EXPECT_NEAR(rp.head<3>().squaredNorm(), expect, 1e-10 * expect);
      const SpinObjective with_axis(spec.name(), c, axis, SpinWeights{1.0, 0.0, 1.0});
      const Eigen::VectorXd ra = residualsFromMoments(momentsWithInertia(5000.0, c, P), with_axis);
      EXPECT_NEAR(ra.tail<2>().norm(), 0.0, 1e-9);  // E_axis = 0: the spin axis is principal
      // ... while the random frame is not (E_axis > 0 there).
      EXPECT_GT(residualsFromMoments(m, with_axis).tail<2>().norm(), 1e-6);
    }
  }
}

TEST(Objectives, EnergyOfStructure) {
  const Problem pr = makeProblem(3, 21);
  auto grid = std::make_shared<CellGrid>();
  grid->geom = pr.geom;
  grid->cells = pr.cells;
  grid->rebuildLookup();  // cells are already sorted: the order is unchanged
  ASSERT_EQ(grid->cells, pr.cells);
  Structure s = Structure::uniform(grid, 0.5);
  for (size_t i = 0; i < pr.tau.size(); ++i) s.setUniform(i, pr.tau[i]);
  for (const ObjectivePtr& spec : {ObjectivePtr(standSpec()), ObjectivePtr(spinSpec())}) {
    const UniformTauObjective obj(spec, pr.geom, pr.body, pr.cells);
    Eigen::VectorXd r(obj.numResiduals());
    ASSERT_TRUE(obj.Evaluate(pr.tau.data(), r.data(), nullptr));
    const double e = energy(pr.body, s, *spec);
    EXPECT_NEAR(e, 0.5 * r.squaredNorm(), 1e-9 * std::max(1.0, e));
  }
  // Stand energy is half the squared com distance.
  const Moments m = carved(pr, pr.tau);
  const double d = comDistance(m, standSpec()->target());
  EXPECT_NEAR(energy(pr.body, s, *standSpec()), 0.5 * d * d, 1e-9 * std::max(1.0, d * d));
}

TEST(Objectives, GoalOptionsValidation) {
  std::string why;
  EXPECT_TRUE(StandGoal().IsValid(&why)) << why;
  EXPECT_TRUE(SpinGoal().IsValid(&why)) << why;
  EXPECT_TRUE(YoyoGoal(0).IsValid(&why)) << why;
  SpinningGoal::Options o;
  o.weights.w_com = -1.0;
  EXPECT_FALSE(SpinGoal(o).IsValid(&why));
  EXPECT_NE(why.find("SpinWeights::w_com"), std::string::npos) << why;
  o = SpinningGoal::Options();
  o.weights = SpinWeights{0.0, 0.0, 0.0};
  EXPECT_FALSE(SpinGoal(o).IsValid(&why));
  o = SpinningGoal::Options();
  o.spin_point = Eigen::Vector3d(0.0, std::nan(""), 0.0);
  EXPECT_FALSE(YoyoGoal(1, o).IsValid(&why));
  EXPECT_FALSE(YoyoGoal(2).IsValid(&why));  // a yo-yo spins about x or y
  EXPECT_NE(why.find("YoyoGoal::axis"), std::string::npos) << why;
  StandGoal::Options s;
  s.target = Eigen::Vector2d(std::nan(""), 0.0);
  EXPECT_FALSE(StandGoal(s).IsValid(&why));
  s = StandGoal::Options();
  s.min_margin_mm = -1.0;
  EXPECT_FALSE(StandGoal(s).IsValid(&why));
  EXPECT_NE(why.find("StandGoal::min_margin_mm"), std::string::npos) << why;
  const Problem pr = makeProblem(2, 1);
  EXPECT_THROW(UniformTauObjective(nullptr, pr.geom, pr.body, pr.cells), Error);
}

// A goal resolves its defaults on the model: the stand target is the contact centroid, the
// top's spin point the contact centre at ground height, and a given point is moved from the
// input frame into the model frame.
TEST(Objectives, GoalsResolveTheirDefaultsOnTheModel) {
  TriMesh box;  // any mesh: only the yo-yo reads it (its bounding box)
  box.vertices = {{0, 0, 0}, {10, 0, 0}, {0, 20, 0}, {0, 0, 30}};
  box.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  GoalModel gm;
  gm.outer = &box;
  gm.contact.centroid = Eigen::Vector2d(3.0, 4.0);
  gm.contact.ground_z = 0.0;
  gm.contact.hull = {{0, 0}, {10, 0}, {0, 20}};
  gm.origin_mm = Eigen::Vector3d(100.0, 200.0, 0.0);
  const ObjectivePtr stand = StandGoal().resolve(gm);
  EXPECT_EQ(stand->name(), "stand");
  EXPECT_NEAR((stand->anchor().head<2>() - Eigen::Vector2d(3.0, 4.0)).norm(), 0.0, 1e-12);
  StandGoal::Options s;
  s.target = Eigen::Vector2d(101.0, 202.0);  // input frame
  EXPECT_NEAR((StandGoal(s).resolve(gm)->anchor().head<2>() - Eigen::Vector2d(1.0, 2.0)).norm(),
              0.0, 1e-12);
  const ObjectivePtr yoyo = YoyoGoal(1).resolve(gm);
  EXPECT_EQ(yoyo->name(), "yoyo");
  EXPECT_NEAR((yoyo->anchor() - Eigen::Vector3d(5.0, 10.0, 15.0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(dynamic_cast<const SpinObjective&>(*yoyo).axis(), 1);
}

TEST(Objectives, DegenerateVolumeIsReported) {
  const Problem pr = makeProblem(2, 1);
  // Base = half the cells' own region: carving every cell leaves a negative volume.
  Moments base;
  for (const Ijk& c : pr.cells) base += hollowBoxMoments(pr.geom, c, 0.0);
  base.v *= 0.5;
  base.p *= 0.5;
  base.pp *= 0.5;
  const UniformTauObjective obj(standSpec(), pr.geom, base, pr.cells);
  std::vector<double> tau(obj.numCells(), 0.0);
  Eigen::VectorXd r(2);
  EXPECT_FALSE(obj.Evaluate(tau.data(), r.data(), nullptr));
  EXPECT_THROW(residualsFromMoments(Moments{}, *standSpec()), Error);
}

}  // namespace
}  // namespace sfcarve
