#include "sfcarve/optimize/solve.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <memory>
#include <random>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"

namespace sfcarve {
namespace {

// A hand-built n^3 block of carvable cells inside a larger lattice-box body (margin cells of
// solid on each side, more on the +u1 side so the solid is not symmetric).
struct Fixture {
  std::shared_ptr<CellGrid> grid;
  Moments body;
};

Fixture makeFixture(int n, double edge_mm = 2.0) {
  Fixture f;
  f.grid = std::make_shared<CellGrid>();
  f.grid->geom = LatticeGeometry::make(edge_mm, 30.0, Eigen::Vector3d(40.0, -25.0, 10.0));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) f.grid->cells.push_back(Ijk(i, j, k));
  f.grid->rebuildLookup();
  f.body = boxMoments(f.grid->geom, Eigen::Vector3d(-2.0, -2.0, -2.0),
                      Eigen::Vector3d(n + 3.0, n + 2.0, n + 2.0));
  return f;
}

// Independent com of the result: body minus every void of the returned structure.
Eigen::Vector3d independentCom(const Fixture& f, const Structure& s) {
  return (f.body - voidMoments(s)).centreOfMass();
}

Eigen::Vector2d xy(const Eigen::Vector3d& p) { return Eigen::Vector2d(p.x(), p.y()); }

// The solve input of a fixture: its body and grid, nothing fixed.
SolveInput inputOf(const Fixture& f) {
  SolveInput in;
  in.body = f.body;
  in.grid = f.grid;
  return in;
}

// Cells whose tau ends on a bound (0 or 1/2).
size_t cellsOnABound(const SolveResult& r) {
  size_t n = 0;
  for (double t : r.tau) n += (t <= 1e-9 || t >= 0.5 - 1e-9);
  return n;
}

void expectInBounds(const SolveResult& r) {
  for (double t : r.tau) {
    ASSERT_TRUE(std::isfinite(t));
    EXPECT_GE(t, 0.0);
    EXPECT_LE(t, 0.5);
  }
}

TEST(Solve, StandReachesTarget) {
  const Fixture f = makeFixture(12);
  SolveInput in = inputOf(f);
  SolveOptions opt;
  const Eigen::Vector2d solid_com = xy(f.body.centreOfMass());
  opt.target = solid_com + Eigen::Vector2d(0.6, -0.4);
  const SolveResult r = solveContinuous(in, opt);
  ASSERT_EQ(r.tau.size(), f.grid->size());
  expectInBounds(r);
  const Eigen::Vector3d com = independentCom(f, r.structure);
  const double d = (xy(com) - opt.target).norm();
  EXPECT_LT(d, 1e-5) << r.brief_report;
  EXPECT_NEAR(r.distance_mm, d, 1e-9);
  EXPECT_LT((r.com - com).norm(), 1e-9);
  EXPECT_TRUE(r.converged) << r.brief_report;
  EXPECT_LT(r.final_cost, r.initial_cost);
  EXPECT_NEAR(r.final_cost, 0.5 * d * d, 1e-12);
  // Initial cost: the solid-start objective at tau_start everywhere, computed independently.
  Structure start = Structure::uniform(f.grid, opt.tau_start);
  const Eigen::Vector3d c0 = independentCom(f, start);
  EXPECT_NEAR(r.initial_cost, 0.5 * (xy(c0) - opt.target).squaredNorm(), 1e-9);
  EXPECT_GT(r.iterations, 0);
  EXPECT_EQ(r.num_free, f.grid->size());
  // Carving happened: some cell is well below its start.
  double min_tau = 0.5;
  for (double t : r.tau) min_tau = std::min(min_tau, t);
  EXPECT_LT(min_tau, 0.4);
}

TEST(Solve, FixedCellsContributeExactly) {
  const Fixture f = makeFixture(8);
  const size_t n = f.grid->size();
  SolveInput in = inputOf(f);
  in.free.assign(n, 1);
  in.fixed = Structure::uniform(f.grid, 0.5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(0.0, 0.5);
  size_t num_fixed = 0;
  for (size_t c = 0; c < n; ++c) {
    if (f.grid->cells[c].z() < 3) {  // the bottom layers are "dithered": per-face offsets
      in.free[c] = 0;
      for (auto& o : in.fixed.off[c]) o = d(rng);
      ++num_fixed;
    }
  }
  // Garbage in the free cells' entries of `fixed` must be ignored.
  for (size_t c = 0; c < n; ++c)
    if (in.free[c]) in.fixed.off[c].fill(0.01);
  SolveOptions opt;
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(-0.08, 0.06);
  const SolveResult r = solveContinuous(in, opt);
  expectInBounds(r);
  EXPECT_EQ(r.num_free, n - num_fixed);
  for (size_t c = 0; c < n; ++c) {
    if (!in.free[c]) {
      EXPECT_EQ(r.structure.off[c], in.fixed.off[c]);
      double mean = 0.0;
      for (double o : in.fixed.off[c]) mean += o / 6.0;
      EXPECT_NEAR(r.tau[c], mean, 1e-15);
    } else {
      for (double o : r.structure.off[c]) EXPECT_EQ(o, r.tau[c]);
    }
  }
  const Eigen::Vector3d com = independentCom(f, r.structure);
  EXPECT_LT((r.com - com).norm(), 1e-9);
  EXPECT_LT((xy(com) - opt.target).norm(), 1e-5) << r.brief_report;

  // Dropping the fixed voids changes the answer (they are really used).
  SolveInput solid_fixed = in;
  solid_fixed.fixed = Structure{};
  const SolveResult r2 = solveContinuous(solid_fixed, opt);
  double diff = 0.0;
  for (size_t c = 0; c < n; ++c)
    if (in.free[c]) diff = std::max(diff, std::abs(r2.tau[c] - r.tau[c]));
  EXPECT_GT(diff, 1e-4);
  for (size_t c = 0; c < n; ++c) {
    if (!in.free[c]) {
      EXPECT_EQ(r2.tau[c], 0.5);
    }
  }
}

TEST(Solve, SolidStartIsStationary) {
  const Fixture f = makeFixture(6);
  SolveInput in = inputOf(f);
  in.tau_init.assign(f.grid->size(), 0.5);
  SolveOptions opt;
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(1.0, 0.0);
  const SolveResult r = solveContinuous(in, opt);
  // Zero gradient at tau = 1/2: Ceres stops at once and nothing is carved.
  for (double t : r.tau) EXPECT_EQ(t, 0.5);
  EXPECT_LE(r.iterations, 1);
  EXPECT_EQ(r.final_cost, r.initial_cost);
  EXPECT_NEAR(r.distance_mm, 1.0, 1e-9);
  // The API refuses tau_start = 0.5 for that reason.
  opt.tau_start = 0.5;
  std::string why;
  EXPECT_FALSE(opt.IsValid(&why));
  in.tau_init.clear();
  EXPECT_THROW(solveContinuous(in, opt), Error);
}

TEST(Solve, UnreachableTargetIsBestEffort) {
  const Fixture f = makeFixture(8);
  SolveInput in = inputOf(f);
  SolveOptions opt;
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(1000.0, 0.0);
  const SolveResult r = solveContinuous(in, opt);
  expectInBounds(r);
  EXPECT_GT(r.distance_mm, 900.0);
  EXPECT_LE(r.final_cost, r.initial_cost);
  const Eigen::Vector3d com = independentCom(f, r.structure);
  EXPECT_LT((r.com - com).norm(), 1e-9);
  // Best effort: the com moved toward the target compared with the start.
  Structure start = Structure::uniform(f.grid, opt.tau_start);
  const double d0 = (xy(independentCom(f, start)) - opt.target).norm();
  EXPECT_LT(r.distance_mm, d0 - 0.1);
  // A bounded optimum (KKT): the projected gradient vanishes (it is ~1 at the start, where
  // every cell has a gradient of order 6 D w^2 |c_i - c| r / V).
  EXPECT_LT(r.projected_gradient, 1e-8) << r.message;
  // Most cells end on a bound (the projected gradient pushes everything one way).
  EXPECT_GT(cellsOnABound(r), r.tau.size() / 2);
}

TEST(Solve, ThreadCountDoesNotChangeTau) {
  const Fixture f = makeFixture(10);
  SolveInput in = inputOf(f);
  SolveOptions opt;
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(0.7, 1.1);
  opt.num_threads = 1;
  const SolveResult a = solveContinuous(in, opt);
  opt.num_threads = 2;
  const SolveResult b = solveContinuous(in, opt);
  ASSERT_EQ(a.tau.size(), b.tau.size());
  double diff = 0.0;
  for (size_t c = 0; c < a.tau.size(); ++c) diff = std::max(diff, std::abs(a.tau[c] - b.tau[c]));
  EXPECT_LE(diff, 1e-9);
  // Same input twice: identical output.
  const SolveResult c = solveContinuous(in, opt);
  EXPECT_EQ(b.tau, c.tau);
}

// Ceres with parameter blocks of several cells (ceres_block_cells) and the IDENTITY
// preconditioner: the same optimum as one block per cell, a reachable target reached, and an
// unreachable one a KKT point after the active-set rounds (which hold single cells of a block
// through a SubsetManifold, or whole blocks); the same tau at 1 and 2 threads.
TEST(Solve, GroupedParameterBlocksReachTheSameOptimum) {
  const Fixture f = makeFixture(12);  // 1,728 cells
  SolveInput in = inputOf(f);
  // Reachable; unreachable (ends 0.497 mm away after two active-set rounds: without the
  // SubsetManifold holding, the projected gradient stays at ~1e-3 after up to 8 rounds).
  for (const Eigen::Vector2d& shift : {Eigen::Vector2d(0.6, -0.4), Eigen::Vector2d(2.0, 0.3)}) {
    SolveOptions opt;
    opt.method = SolveMethod::kCeres;
    opt.target = xy(f.body.centreOfMass()) + shift;
    opt.ceres_identity_preconditioner = true;
    opt.ceres_block_cells = 1;
    const SolveResult one = solveContinuous(in, opt);
    for (int bc : {8, 24}) {  // 216 / 72 blocks
      opt.ceres_block_cells = bc;
      opt.num_threads = 1;
      const SolveResult grouped = solveContinuous(in, opt);
      opt.num_threads = 2;
      const SolveResult grouped2 = solveContinuous(in, opt);
      EXPECT_EQ(grouped.tau, grouped2.tau);
      expectInBounds(grouped);
      EXPECT_LT((grouped.com - independentCom(f, grouped.structure)).norm(), 1e-9);
      if (shift.x() < 1.0) {
        EXPECT_LT(grouped.distance_mm, 1e-5) << grouped.brief_report;
        EXPECT_LT(one.distance_mm, 1e-5) << one.brief_report;
        continue;
      }
      EXPECT_GT(grouped.distance_mm, 0.3);
      EXPECT_GT(grouped.rounds, 1) << grouped.brief_report;  // the active-set rounds ran
      EXPECT_LT(grouped.projected_gradient, 1e-8) << bc << ": " << grouped.message;
      EXPECT_LT(one.projected_gradient, 1e-8) << one.message;
      EXPECT_NEAR(grouped.distance_mm, one.distance_mm, 1e-6 * one.distance_mm) << bc;
      double diff = 0.0;
      for (size_t c = 0; c < one.tau.size(); ++c)
        diff = std::max(diff, std::abs(one.tau[c] - grouped.tau[c]));
      EXPECT_LT(diff, 1e-6) << bc;
    }
  }
  SolveOptions bad;
  bad.ceres_block_cells = 0;
  EXPECT_FALSE(bad.IsValid(nullptr));
}

// Solves the spin goal about a point beside and below the fixture's com with *opt (goal and
// spin point set here) and checks that the energy fell and that final_cost is the spin energy
// of the returned structure, computed independently.
SolveResult expectSpinEnergyFalls(const Fixture& f, SolveOptions* opt) {
  opt->goal = Goal::kSpin;
  const Eigen::Vector3d c = f.body.centreOfMass();
  opt->spin_point = Eigen::Vector3d(c.x() + 0.5, c.y() - 0.3, c.z() - 10.0);
  const SolveResult r = solveContinuous(inputOf(f), *opt);
  expectInBounds(r);
  EXPECT_LT(r.final_cost, r.initial_cost);
  EXPECT_NEAR(r.final_cost, energy(f.body - voidMoments(r.structure), opt->objective()),
              1e-9 * std::max(1.0, r.final_cost));
  return r;
}

TEST(Solve, SpinReducesEnergy) {
  SolveOptions opt;
  expectSpinEnergyFalls(makeFixture(6), &opt);
}

TEST(Solve, BadInputThrows) {
  const Fixture f = makeFixture(3);
  SolveInput in;
  in.body = f.body;
  SolveOptions opt;
  EXPECT_THROW(solveContinuous(in, opt), Error);  // null grid
  in.grid = f.grid;
  in.free.assign(2, 1);
  EXPECT_THROW(solveContinuous(in, opt), Error);  // wrong size
  in.free.clear();
  in.tau_init.assign(1, 0.3);
  EXPECT_THROW(solveContinuous(in, opt), Error);
  in.tau_init.clear();
  opt.num_threads = 0;
  EXPECT_THROW(solveContinuous(in, opt), Error);
  opt.num_threads = 1;
  opt.max_iterations = 0;
  std::string why;
  EXPECT_FALSE(opt.IsValid(&why));
  opt.max_iterations = 10;
  // No free cells: nothing to solve, the fixed structure's com is returned.
  in.free.assign(f.grid->size(), 0);
  const SolveResult r = solveContinuous(in, opt);
  EXPECT_EQ(r.num_free, 0u);
  EXPECT_LT((r.com - f.body.centreOfMass()).norm(), 1e-9);
}

// ---- The low-rank solver (SolveMethod::kLowRank) ----

SolveOptions lowRank(SolveOptions opt) {
  opt.method = SolveMethod::kLowRank;
  return opt;
}

TEST(SolveLowRank, StandReachesTarget) {
  const Fixture f = makeFixture(12);
  SolveInput in = inputOf(f);
  SolveOptions opt = lowRank(SolveOptions());
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(0.6, -0.4);
  const SolveResult r = solveContinuous(in, opt);
  expectInBounds(r);
  const Eigen::Vector3d com = independentCom(f, r.structure);
  const double d = (xy(com) - opt.target).norm();
  EXPECT_LT(d, 1e-5) << r.brief_report;
  EXPECT_NEAR(r.distance_mm, d, 1e-9);
  EXPECT_TRUE(r.converged) << r.brief_report;
  EXPECT_EQ(r.rounds, 1);
  EXPECT_GT(r.iterations, 0);
  EXPECT_EQ(r.brief_report.rfind("low-rank", 0), 0u) << r.brief_report;
  // A small move: most cells stay carved part-way (not pushed to a bound).
  size_t interior = 0;
  for (double t : r.tau) interior += (t > 1e-9 && t < 0.5 - 1e-9);
  EXPECT_GT(interior, r.tau.size() / 2);
}

TEST(SolveLowRank, UnreachableTargetIsKktAndNoWorseThanCeres) {
  const Fixture f = makeFixture(8);
  SolveInput in = inputOf(f);
  SolveOptions opt;
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(1000.0, 0.0);
  opt.method = SolveMethod::kCeres;
  const SolveResult ceres = solveContinuous(in, opt);
  opt.method = SolveMethod::kLowRank;
  const SolveResult r = solveContinuous(in, opt);
  expectInBounds(r);
  EXPECT_LT(r.projected_gradient, 1e-8) << r.message;
  EXPECT_LE(r.final_cost, ceres.final_cost * (1.0 + 1e-9)) << r.brief_report;
  const Eigen::Vector3d com = independentCom(f, r.structure);
  EXPECT_LT((r.com - com).norm(), 1e-9);
  EXPECT_GT(cellsOnABound(r), r.tau.size() / 2);
}

// Several pass blocks (10,648 cells): identical tau at 1 and 2 TBB threads.
TEST(SolveLowRank, ThreadCountDoesNotChangeTau) {
  const Fixture f = makeFixture(22);
  SolveInput in = inputOf(f);
  for (const Eigen::Vector2d& shift : {Eigen::Vector2d(0.7, 1.1), Eigen::Vector2d(400.0, 0.0)}) {
    SolveOptions opt = lowRank(SolveOptions());
    opt.target = xy(f.body.centreOfMass()) + shift;
    SolveResult a, b;
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
      a = solveContinuous(in, opt);
    }
    {
      tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
      b = solveContinuous(in, opt);
    }
    EXPECT_EQ(a.tau, b.tau);
    EXPECT_EQ(a.iterations, b.iterations);
    EXPECT_GT(a.iterations, 0);
  }
}

TEST(SolveLowRank, SpinReducesEnergy) {
  const Fixture f = makeFixture(6);
  SolveOptions opt = lowRank(SolveOptions());
  const SolveResult r = expectSpinEnergyFalls(f, &opt);
  opt.method = SolveMethod::kCeres;
  const SolveResult ceres = solveContinuous(inputOf(f), opt);
  EXPECT_LE(r.final_cost, ceres.final_cost * 1.01) << r.brief_report << " / " << ceres.brief_report;
}

TEST(SolveLowRank, FixedCellsAndWarmStart) {
  const Fixture f = makeFixture(7);
  const size_t n = f.grid->size();
  SolveInput in = inputOf(f);
  in.free.assign(n, 1);
  in.fixed = Structure::uniform(f.grid, 0.5);
  for (size_t c = 0; c < n; c += 3) {
    in.free[c] = 0;
    in.fixed.off[c] = {0.1, 0.2, 0.15, 0.1, 0.3, 0.12};
  }
  in.tau_init.assign(n, 0.3);
  SolveOptions opt = lowRank(SolveOptions());
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(-0.15, 0.1);
  const SolveResult r = solveContinuous(in, opt);
  expectInBounds(r);
  for (size_t c = 0; c < n; ++c)
    if (!in.free[c]) {
      EXPECT_EQ(r.structure.off[c], in.fixed.off[c]);
    }
  const Eigen::Vector3d com = independentCom(f, r.structure);
  EXPECT_LT((r.com - com).norm(), 1e-9);
  EXPECT_LT((xy(com) - opt.target).norm(), 1e-5) << r.brief_report;
}

TEST(SolveLowRank, AutoChoosesByGridSize) {
  const Fixture f = makeFixture(6);
  SolveInput in = inputOf(f);
  SolveOptions opt;
  opt.target = xy(f.body.centreOfMass()) + Eigen::Vector2d(0.2, 0.1);
  EXPECT_EQ(opt.method, SolveMethod::kAuto);
  const SolveResult small = solveContinuous(in, opt);
  EXPECT_NE(small.brief_report.rfind("low-rank", 0), 0u) << small.brief_report;
  opt.low_rank_min_cells = f.grid->size();
  const SolveResult large = solveContinuous(in, opt);
  EXPECT_EQ(large.brief_report.rfind("low-rank", 0), 0u) << large.brief_report;
}

}  // namespace
}  // namespace sfcarve
