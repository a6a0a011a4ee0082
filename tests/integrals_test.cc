// The body-vs-box check (meshMoments of a box mesh == boxMoments) is in objectives_test.cc,
// because this executable links only sfcarve_integrals (sfcarve_body is not a dependency).
#include "sfcarve/lattice/integrals.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <memory>
#include <random>

#include "sfcarve/core/error.h"

namespace sfcarve {
namespace {

// Relative distance of two moment sets, each part scaled by its own magnitude.
double relErr(const Moments& a, const Moments& b) {
  const double ev = std::abs(a.v - b.v) / std::max(std::abs(b.v), 1e-300);
  const double ep = (a.p - b.p).norm() / std::max(b.p.norm(), 1e-300);
  const double epp = (a.pp - b.pp).norm() / std::max(b.pp.norm(), 1e-300);
  return std::max(ev, std::max(ep, epp));
}

// Independent tensor-product Gauss-Legendre quadrature of {1, p, p p^T} over the box
// o + A([lo,hi]) with `split` sub-intervals per axis and 3 nodes each (exact for degree 5).
Moments quadrature(const LatticeGeometry& g, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                   int split) {
  const double x[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
  const double wt[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
  const double jac = std::abs(g.A.determinant());
  Moments m;
  const Eigen::Vector3d h = (hi - lo) / split;
  for (int a = 0; a < split; ++a)
    for (int b = 0; b < split; ++b)
      for (int c = 0; c < split; ++c)
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) {
              const Eigen::Vector3d u(lo.x() + h.x() * (a + 0.5 + 0.5 * x[i]),
                                      lo.y() + h.y() * (b + 0.5 + 0.5 * x[j]),
                                      lo.z() + h.z() * (c + 0.5 + 0.5 * x[k]));
              const double w = wt[i] * wt[j] * wt[k] * 0.125 * h.prod() * jac;
              const Eigen::Vector3d p = g.origin + g.A * u;
              m.v += w;
              m.p += w * p;
              m.pp += w * p * p.transpose();
            }
  return m;
}

// Midpoint sum with n^3 samples (an independent, slowly converging check).
Moments midpoint(const LatticeGeometry& g, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                 int n) {
  const double jac = std::abs(g.A.determinant());
  const Eigen::Vector3d h = (hi - lo) / n;
  Moments m;
  for (int a = 0; a < n; ++a)
    for (int b = 0; b < n; ++b)
      for (int c = 0; c < n; ++c) {
        const Eigen::Vector3d u =
            lo + Eigen::Vector3d(h.x() * (a + 0.5), h.y() * (b + 0.5), h.z() * (c + 0.5));
        const double w = h.prod() * jac;
        const Eigen::Vector3d p = g.origin + g.A * u;
        m.v += w;
        m.p += w * p;
        m.pp += w * p * p.transpose();
      }
  return m;
}

LatticeGeometry randomGeometry(std::mt19937& rng) {
  std::uniform_real_distribution<double> d(-2.0, 2.0);
  LatticeGeometry g;
  do {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) g.A(r, c) = d(rng);
  } while (std::abs(g.A.determinant()) < 0.3);
  g.Ainv = g.A.inverse();
  g.origin = Eigen::Vector3d(d(rng), d(rng), d(rng)) * 10.0;
  return g;
}

void randomBox(std::mt19937& rng, Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  std::uniform_real_distribution<double> d(-5.0, 5.0), w(0.05, 3.0);
  for (int k = 0; k < 3; ++k) {
    (*lo)[k] = d(rng);
    (*hi)[k] = (*lo)[k] + w(rng);
  }
}

TEST(Integrals, BoxMatchesGaussLegendreOnRandomA) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 20; ++trial) {
    const LatticeGeometry g = randomGeometry(rng);
    Eigen::Vector3d lo, hi;
    randomBox(rng, &lo, &hi);
    const Moments closed = boxMoments(g, lo, hi);
    const Moments quad = quadrature(g, lo, hi, 2);
    EXPECT_LT(relErr(closed, quad), 1e-9) << "trial " << trial;
    EXPECT_GT(closed.v, 0.0);
  }
}

TEST(Integrals, BoxMatchesConvergingMidpointSum) {
  std::mt19937 rng(7);
  const LatticeGeometry g = randomGeometry(rng);
  Eigen::Vector3d lo, hi;
  randomBox(rng, &lo, &hi);
  const Moments closed = boxMoments(g, lo, hi);
  // Midpoint error is O(h^2): it must shrink by ~4x per halving and approach the closed form.
  const double e1 = relErr(midpoint(g, lo, hi, 16), closed);
  const double e2 = relErr(midpoint(g, lo, hi, 32), closed);
  const double e3 = relErr(midpoint(g, lo, hi, 64), closed);
  EXPECT_LT(e2, 0.35 * e1);
  EXPECT_LT(e3, 0.35 * e2);
  EXPECT_LT(e3, 1e-3);
}

TEST(Integrals, ReferencePointAndShift) {
  std::mt19937 rng(99);
  const LatticeGeometry g = randomGeometry(rng);
  Eigen::Vector3d lo, hi;
  randomBox(rng, &lo, &hi);
  const Eigen::Vector3d ref(3.0, -7.0, 11.0);
  const Moments world = boxMoments(g, lo, hi);
  const Moments rel = boxMoments(g, lo, hi, ref);
  EXPECT_LT(relErr(shiftMoments(rel, ref, Eigen::Vector3d::Zero()), world), 1e-12);
  EXPECT_LT(relErr(shiftMoments(world, Eigen::Vector3d::Zero(), ref), rel), 1e-12);
  // The central second moment is translation invariant.
  EXPECT_LT((rel.centralSecond() - world.centralSecond()).norm(),
            1e-10 * world.centralSecond().norm());
}

TEST(Integrals, EmptyBoxIsZero) {
  const LatticeGeometry g = LatticeGeometry::make(2.0, 30.0);
  const Moments m = boxMoments(g, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 1));
  EXPECT_EQ(m.v, 0.0);
  EXPECT_EQ(m.p.norm(), 0.0);
  EXPECT_EQ(hollowBoxMoments(g, Ijk(1, 2, 3), 0.5).v, 0.0);
  EXPECT_EQ(hollowBoxMoments(g, Ijk(1, 2, 3), 0.7).v, 0.0);
  EXPECT_EQ(hollowBoxMomentsDerivative(g, Ijk(1, 2, 3), 0.5).v, 0.0);
}

TEST(Integrals, HollowBoxUniformTauMatchesBox) {
  const LatticeGeometry g = LatticeGeometry::make(2.5, 30.0, Eigen::Vector3d(1, 2, 3));
  const Ijk cell(3, -2, 5);
  for (double tau : {0.0, 0.1, 0.25, 0.45}) {
    const Eigen::Vector3d base = cell.cast<double>();
    const Moments box = boxMoments(g, base + Eigen::Vector3d::Constant(tau),
                                   base + Eigen::Vector3d::Constant(1.0 - tau));
    EXPECT_LT(relErr(hollowBoxMoments(g, cell, tau), box), 1e-14);
    const FaceOffsets off{tau, tau, tau, tau, tau, tau};
    EXPECT_LT(relErr(hollowBoxMoments(g, cell, off), box), 1e-14);
    // Volume: |det A| (1 - 2 tau)^3.
    EXPECT_NEAR(hollowBoxMoments(g, cell, tau).v, g.det() * std::pow(1 - 2 * tau, 3),
                1e-12 * g.det());
  }
}

TEST(Integrals, HollowBoxPerFaceOffsets) {
  std::mt19937 rng(5);
  const LatticeGeometry g = randomGeometry(rng);
  std::uniform_real_distribution<double> d(0.0, 0.5);
  for (int trial = 0; trial < 10; ++trial) {
    FaceOffsets off;
    for (auto& o : off) o = d(rng);
    const Ijk cell(trial, -trial, 2);
    const Eigen::Vector3d base = cell.cast<double>();
    const Eigen::Vector3d lo = base + Eigen::Vector3d(off[0], off[2], off[4]);
    const Eigen::Vector3d hi = base + Eigen::Vector3d(1 - off[1], 1 - off[3], 1 - off[5]);
    EXPECT_LT(relErr(hollowBoxMoments(g, cell, off), quadrature(g, lo, hi, 1)), 1e-9);
  }
}

// The first-moment form is the v and p of hollowBoxMoments bit for bit (refine's stand
// energy relies on this), including empty boxes, with a reference point.
TEST(Integrals, HollowBoxFirstMomentsAreTheSameBits) {
  std::mt19937 rng(6);
  const LatticeGeometry g = randomGeometry(rng);
  const Eigen::Vector3d ref(0.3, -1.7, 2.9);
  std::uniform_real_distribution<double> d(0.0, 0.6);  // > 1/2 sums: some boxes are empty
  int empty = 0;
  for (int trial = 0; trial < 200; ++trial) {
    FaceOffsets off;
    for (auto& o : off) o = d(rng);
    if (trial % 7 == 0) off[size_t(trial % 6)] = 0.0;
    const Ijk cell(trial % 13 - 6, 3 - trial % 5, trial % 3);
    const Moments full = hollowBoxMoments(g, cell, off, ref);
    double v = -1.0;
    Eigen::Vector3d p = Eigen::Vector3d::Constant(-1.0);
    hollowBoxFirstMoments(g, cell, off, ref, &v, &p);
    EXPECT_EQ(v, full.v) << trial;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(p[k], full.p[k]) << trial;
    empty += full.v == 0.0;
  }
  EXPECT_GT(empty, 0);
  EXPECT_LT(empty, 200);
}

TEST(Integrals, UniformTauDerivativeMatchesFiniteDifference) {
  std::mt19937 rng(77);
  for (int trial = 0; trial < 6; ++trial) {
    const LatticeGeometry g = trial == 0 ? LatticeGeometry::make(1.0, 30.0) : randomGeometry(rng);
    const Ijk cell(trial - 2, 1, trial);
    const Eigen::Vector3d ref = trial % 2 ? cellCentre(g, cell) : Eigen::Vector3d::Zero();
    for (double tau : {0.0, 0.05, 0.2, 0.33, 0.45, 0.49}) {
      const double h = 1e-5;
      const Moments mp = hollowBoxMoments(g, cell, tau + h, ref);
      const Moments mm = hollowBoxMoments(g, cell, tau - h, ref);
      Moments fd = mp - mm;
      fd.v /= 2 * h;
      fd.p /= 2 * h;
      fd.pp /= 2 * h;
      const Moments an = hollowBoxMomentsDerivative(g, cell, tau, ref);
      EXPECT_LT(std::abs(an.v - fd.v), 1e-7 * std::max(1.0, std::abs(an.v)) * g.A.norm());
      EXPECT_LT((an.p - fd.p).norm(), 1e-7 * std::max(1.0, an.p.norm()) * g.A.norm());
      EXPECT_LT((an.pp - fd.pp).norm(), 1e-7 * std::max(1.0, an.pp.norm()) * g.A.norm());
      EXPECT_LT(an.v, 0.0);  // removing material from the void as tau grows
    }
  }
}

TEST(Integrals, VoidMomentsSumsCells) {
  auto grid = std::make_shared<CellGrid>();
  grid->geom = LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(-5, 3, 0));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 2; ++j) grid->cells.push_back(Ijk(i, j, i + j));
  grid->rebuildLookup();
  Structure s = Structure::uniform(grid, 0.2);
  s.off[1] = FaceOffsets{0.0, 0.1, 0.3, 0.25, 0.5, 0.0};
  s.setUniform(2, 0.5);  // solid: no void
  Moments expect;
  for (size_t n = 0; n < grid->size(); ++n) {
    const Ijk& c = grid->cells[n];
    const auto& o = s.off[n];
    const Eigen::Vector3d base = c.cast<double>();
    const Eigen::Vector3d lo = base + Eigen::Vector3d(o[0], o[2], o[4]);
    const Eigen::Vector3d hi = base + Eigen::Vector3d(1 - o[1], 1 - o[3], 1 - o[5]);
    if ((hi - lo).minCoeff() > 0) expect += quadrature(grid->geom, lo, hi, 1);
  }
  EXPECT_LT(relErr(voidMoments(s), expect), 1e-9);
  const Eigen::Vector3d ref(1, 1, 1);
  EXPECT_LT(relErr(shiftMoments(voidMoments(s, ref), ref, Eigen::Vector3d::Zero()), expect), 1e-9);
  s.off.pop_back();
  EXPECT_THROW(voidMoments(s), Error);
}

}  // namespace
}  // namespace sfcarve
