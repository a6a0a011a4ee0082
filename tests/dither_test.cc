// Tests of ghost-cell dithering. Ground truth for support is the independent full checker
// isSupportFree(); the hand-built expectations are derived from the rule in the comments.
#include "sfcarve/optimize/dither.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/support.h"
#include "test_grids.h"

namespace sfcarve {
namespace {

constexpr double kTauMin = 0.1;

using testing::makeGrid;

std::shared_ptr<CellGrid> boxGrid(int n) {
  std::vector<Ijk> cells;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) cells.push_back(Ijk(i, j, k));
  return makeGrid(cells);
}

std::shared_ptr<CellGrid> randomGrid(std::mt19937* rng, int n, int shape) {
  return testing::randomGrid(rng, n, shape, Ijk(-2, 1, -4));
}

// Lattice-approximated ball (cells whose centre is inside radius r), no holes.
std::shared_ptr<CellGrid> ballGrid(double r) {
  std::vector<Ijk> cells;
  const int m = int(r) + 1;
  for (int i = -m; i < m; ++i)
    for (int j = -m; j < m; ++j)
      for (int k = -m; k < m; ++k) {
        const double x = i + 0.5, y = j + 0.5, z = k + 0.5;
        if (x * x + y * y + z * z < r * r) cells.push_back(Ijk(i, j, k));
      }
  return makeGrid(cells);
}

// Random tau: iid (kind 0) with ~45% seeds, ~20% non-seed ghosts, rest solid-ish; or a smooth
// pattern (kind 1) crossing all three ranges.
std::vector<double> randomTau(std::mt19937* rng, const CellGrid& g, int kind) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> tau(g.size());
  const double p0 = u(*rng) * 6.0, p1 = u(*rng) * 6.0;
  for (size_t c = 0; c < g.size(); ++c) {
    const Ijk& p = g.cells[c];
    if (kind == 0) {
      const double x = u(*rng);
      tau[c] = x < 0.45   ? u(*rng) * 0.5 * kTauMin
               : x < 0.65 ? kTauMin * (0.5 + 0.5 * u(*rng))
                          : kTauMin + u(*rng) * (0.5 - kTauMin);
      if (x < 0.1) tau[c] = 0.0;
    } else {
      const double s = std::sin(0.7 * p.x() + p0) * std::cos(0.5 * p.y() + p1) +
                       0.6 * std::sin(0.9 * p.z() + 0.3 * p.x());
      tau[c] = std::clamp(kTauMin * (0.6 + 1.5 * s), 0.0, 0.5);
    }
  }
  return tau;
}

DitherOptions opts() {
  DitherOptions o;
  o.tau_min = kTauMin;
  return o;
}

int32_t id(const CellGrid& g, int i, int j, int k) { return g.find(Ijk(i, j, k)); }

bool hasFace(const DitherResult& r, int axis, const Ijk& v) {
  return std::find(r.opened_faces.begin(), r.opened_faces.end(), Face{axis, v}) !=
         r.opened_faces.end();
}

// Every invariant of a dithering result that does not need the search order.
void checkResult(const CellGrid& g, const std::vector<double>& tau, const DitherResult& r) {
  ASSERT_EQ(r.structure.off.size(), g.size());
  ASSERT_EQ(r.cavity.size(), g.size());
  std::vector<Face> bad;
  EXPECT_TRUE(isSupportFree(r.structure, &bad)) << bad.size() << " unsupported faces";
  EXPECT_EQ(r.num_opened_faces, int64_t(r.opened_faces.size()));
  std::set<std::pair<int32_t, int>> opened;  // (upper cell, axis)
  std::vector<int> opened_count(g.size(), 0);
  for (const Face& f : r.opened_faces) {
    Ijk below = f.v;
    below[f.axis] -= 1;
    const int32_t up = g.find(f.v), dn = g.find(below);
    ASSERT_GE(up, 0);
    ASSERT_GE(dn, 0);
    EXPECT_LT(tau[size_t(up)], 0.5 * kTauMin);
    EXPECT_LT(tau[size_t(dn)], 0.5 * kTauMin);
    EXPECT_TRUE(opened.insert({up, f.axis}).second) << "duplicate opened face";
    EXPECT_EQ(r.cavity[size_t(up)], r.cavity[size_t(dn)]);
    EXPECT_GE(r.cavity[size_t(up)], 0);
    ++opened_count[size_t(up)];
    ++opened_count[size_t(dn)];
  }
  int64_t ghosts = 0, max_cavity = -1;
  for (size_t c = 0; c < g.size(); ++c) {
    const bool ghost = tau[c] <= kTauMin;
    ghosts += ghost;
    EXPECT_EQ(r.cavity[c] >= 0, opened_count[c] > 0);
    max_cavity = std::max<int64_t>(max_cavity, r.cavity[c]);
    for (int a = 0; a < 3; ++a) {
      for (int side = 0; side < 2; ++side) {
        const double o = r.structure.off[c][size_t(2 * a + side)];
        if (!ghost) {
          EXPECT_EQ(o, tau[c]);
          continue;
        }
        // Ghost wall: 0 iff that face was opened, else tau_min.
        Ijk upper = g.cells[c];
        if (side == 1) upper[a] += 1;
        const int32_t up = g.find(upper);
        const bool is_open = up >= 0 && opened.count({up, a}) > 0;
        EXPECT_EQ(o, is_open ? 0.0 : kTauMin) << "cell " << c << " axis " << a;
      }
    }
  }
  EXPECT_EQ(r.num_ghosts, ghosts);
  EXPECT_EQ(r.num_cavities, max_cavity + 1);
}

TEST(Dither, OptionsValidation) {
  DitherOptions o;
  std::string err;
  EXPECT_TRUE(o.IsValid(&err));
  o.tau_min = 0.0;
  EXPECT_FALSE(o.IsValid(&err));
  o.tau_min = 0.6;
  EXPECT_FALSE(o.IsValid(&err));
  const auto g = boxGrid(2);
  EXPECT_THROW(dither(g, std::vector<double>(3, 0.0), opts()), Error);
  EXPECT_THROW(dither(g, std::vector<double>(8, 0.7), opts()), Error);
  EXPECT_NEAR(tauMinFromMm(LatticeGeometry::make(5.0, 30.0), 0.25), 0.25 / (0.98198 * 5.0), 1e-4);
}

TEST(Dither, RandomGhostPatternsEndSupportFree) {
  int64_t refused = 0, opened = 0, cavities = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    std::mt19937 rng(seed);
    const auto grid = randomGrid(&rng, 10 + int(seed % 3), int(seed % 2));
    for (const int kind : {0, 1}) {
      const auto tau = randomTau(&rng, *grid, kind);
      const DitherResult r = dither(grid, tau, opts());
      SCOPED_TRACE(::testing::Message() << "seed " << seed << " kind " << kind);
      checkResult(*grid, tau, r);
      refused += r.num_refused;
      opened += r.num_opened_faces;
      cavities += r.num_cavities;
      // Deterministic.
      const DitherResult again = dither(grid, tau, opts());
      EXPECT_EQ(again.opened_faces, r.opened_faces);
      EXPECT_EQ(again.cavity, r.cavity);
      EXPECT_EQ(again.num_refused, r.num_refused);
    }
  }
  // The patterns exercised both outcomes of the support test.
  EXPECT_GT(refused, 20);
  EXPECT_GT(opened, 200);
  EXPECT_GT(cavities, 10);
}

// All-zero tau: the DFS tries to merge everything. On a ball that would hang the staircase of
// non-carvable cells above the ball (their lower faces are boundary faces), so some openings
// must be refused; the result is support-free on both shapes.
TEST(Dither, AllZeroTauIsCarvedSupportFree) {
  for (const auto& grid : {boxGrid(7), ballGrid(4.6)}) {
    const std::vector<double> tau(grid->size(), 0.0);
    EXPECT_EQ(isSupportFree(Structure::uniform(grid, 0.0)), grid->size() == 343u);
    const DitherResult r = dither(grid, tau, opts());
    checkResult(*grid, tau, r);
    EXPECT_GE(r.num_seeds, 1);
    EXPECT_GT(r.num_opened_faces, 0);
    if (grid->size() != 343u) {
      EXPECT_GT(r.num_refused, 0);
    }
  }
}

// Every face stays present (no cell below tau_min / 2): nothing opened, support-free, on a box
// and on a ball.
TEST(Dither, SolidAndUniformStructures) {
  for (const auto& grid : {boxGrid(5), ballGrid(4.6)}) {
    for (const double t : {0.5, 0.3, kTauMin, 0.7 * kTauMin}) {
      const std::vector<double> tau(grid->size(), t);
      const DitherResult r = dither(grid, tau, opts());
      checkResult(*grid, tau, r);
      EXPECT_EQ(r.num_opened_faces, 0);  // no cell below tau_min / 2: no seeds
      EXPECT_EQ(r.num_seeds, 0);
      EXPECT_TRUE(isSupportFree(Structure::uniform(grid, t)));
    }
  }
}

TEST(Dither, NaiveSetsEveryGhostWallToTauMin) {
  std::mt19937 rng(9);
  const auto grid = randomGrid(&rng, 10, 1);
  const auto tau = randomTau(&rng, *grid, 0);
  DitherOptions o = opts();
  o.naive = true;
  const DitherResult r = dither(grid, tau, o);
  EXPECT_TRUE(r.opened_faces.empty());
  EXPECT_EQ(r.num_cavities, 0);
  checkResult(*grid, tau, r);
  for (size_t c = 0; c < grid->size(); ++c)
    for (const double x : r.structure.off[c]) EXPECT_EQ(x, tau[c] <= kTauMin ? kTauMin : tau[c]);
}

// Block 4^3 with tau 0.3, ghosts X = (1,1,1), Y = X + e0, Z = X + e2 at tau 0.
// DFS: seed X (lowest id); +e0: Y, opening X|Y = F_0(2,1,1) is a straight 2-cell merge, every
// wall above it keeps its other holder -> accepted. +e2: Z, opening X|Z = F_2(1,1,2) would make
// the L of the support test: the walls of W = (2,1,2) (not a ghost) above the edge
// ((2,1,2), e1) would hang -> refused. Z then seeds alone. Expected: 1 opened face, 1 refusal,
// 2 seeds, one cavity {X, Y}.
TEST(Dither, LShapedNotchIsRefusedStraightMergeAccepted) {
  const auto grid = boxGrid(4);
  std::vector<double> tau(grid->size(), 0.3);
  const int32_t x = id(*grid, 1, 1, 1), y = id(*grid, 2, 1, 1), z = id(*grid, 1, 1, 2);
  tau[size_t(x)] = tau[size_t(y)] = tau[size_t(z)] = 0.0;
  const DitherResult r = dither(grid, tau, opts());
  checkResult(*grid, tau, r);
  EXPECT_EQ(r.num_ghosts, 3);
  EXPECT_EQ(r.num_seeds, 2);
  EXPECT_EQ(r.num_refused, 1);
  ASSERT_EQ(r.num_opened_faces, 1);
  EXPECT_TRUE(hasFace(r, 0, Ijk(2, 1, 1)));
  EXPECT_EQ(r.num_cavities, 1);
  EXPECT_EQ(r.cavity[size_t(x)], 0);
  EXPECT_EQ(r.cavity[size_t(y)], 0);
  EXPECT_EQ(r.cavity[size_t(z)], -1);
  // Z's walls stay tau_min, X|Z in particular.
  EXPECT_EQ(r.structure.faceMaterial(2, Ijk(1, 1, 2)), 2 * kTauMin);
}

// Same block, the notch cell W = (2,1,2) is a ghost too: X -> Y (X|Y), Y -> W (Y|W = F_2(2,1,2);
// the lower edge ((2,1,2), e1) of the wall Z|W keeps holder X|Z), W -> Z opens Z|X and Z|W at
// once, so nothing is left above the edge. All four faces of the 2x1x2 block open, no refusal.
TEST(Dither, NotchFilledByAGhostMergesTheWholeBlock) {
  const auto grid = boxGrid(4);
  std::vector<double> tau(grid->size(), 0.3);
  for (const Ijk& c : {Ijk(1, 1, 1), Ijk(2, 1, 1), Ijk(1, 1, 2), Ijk(2, 1, 2)})
    tau[size_t(grid->find(c))] = 0.01;
  const DitherResult r = dither(grid, tau, opts());
  checkResult(*grid, tau, r);
  EXPECT_EQ(r.num_refused, 0);
  EXPECT_EQ(r.num_seeds, 1);
  EXPECT_EQ(r.num_opened_faces, 4);
  EXPECT_EQ(r.num_cavities, 1);
}

// Block 4^3, W = (2,2,2) at tau 0.3, ghosts (1,1,2), (1,2,1), (1,2,2), (2,1,2), (2,2,1) at 0.
// Merging all five would leave the wall G = F_0(2,2,2) (between (1,2,2) and W) with both lower
// edges free, touching material below only at its lowest vertex (2,2,2): the vertex hang of the
// support test. Hand trace in id order:
//   seed (1,1,2): +e0 (2,1,2) opens F_0(2,1,2): accepted.
//                 +e1 (1,2,2) opens F_1(1,2,2): L (1,1,2),(2,1,2),(1,2,2) with notch W -> refused.
//   seed (1,2,1): +e0 (2,2,1) opens F_0(2,2,1): accepted.
//                 +e2 (1,2,2) opens F_2(1,2,2) and F_1(1,2,2) (both neighbours in A): refused.
//   seed (1,2,2): alone.
// So: 2 opened faces, 2 refusals, 3 seeds, 2 cavities; G is never left hanging.
TEST(Dither, WallThatWouldHangFromAVertexIsRefused) {
  const auto grid = boxGrid(4);
  std::vector<double> tau(grid->size(), 0.3);
  for (const Ijk& c : {Ijk(1, 1, 2), Ijk(1, 2, 1), Ijk(1, 2, 2), Ijk(2, 1, 2), Ijk(2, 2, 1)})
    tau[size_t(grid->find(c))] = 0.0;
  const DitherResult r = dither(grid, tau, opts());
  checkResult(*grid, tau, r);
  EXPECT_EQ(r.num_seeds, 3);
  EXPECT_EQ(r.num_refused, 2);
  ASSERT_EQ(r.num_opened_faces, 2);
  EXPECT_TRUE(hasFace(r, 0, Ijk(2, 1, 2)));
  EXPECT_TRUE(hasFace(r, 0, Ijk(2, 2, 1)));
  EXPECT_EQ(r.num_cavities, 2);
  EXPECT_EQ(r.cavity[size_t(id(*grid, 1, 2, 2))], -1);
}

// The same L as above, but the notch W = (2,1,2) is not carvable (shell). The grounded-edge rule
// called the edge ((2,1,2), e1) grounded and merged all three ghosts; W's material overhangs the
// L cavity exactly as a carvable W does, so the trace is that of the carvable case: seed X,
// X|Y accepted (straight merge; W's lower faces keep holder X|Z), Y has no ghost neighbour
// (its +e2 neighbour is W), X|Z refused (W|Z and W|Y would hang on the edge), Z seeds alone.
TEST(Dither, LShapedNotchUnderAShellCellIsRefusedToo) {
  std::vector<Ijk> cells;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k)
        if (Ijk(i, j, k) != Ijk(2, 1, 2)) cells.push_back(Ijk(i, j, k));
  const auto grid = makeGrid(cells);
  std::vector<double> tau(grid->size(), 0.3);
  for (const Ijk& c : {Ijk(1, 1, 1), Ijk(2, 1, 1), Ijk(1, 1, 2)}) tau[size_t(grid->find(c))] = 0.0;
  const DitherResult r = dither(grid, tau, opts());
  checkResult(*grid, tau, r);
  EXPECT_EQ(r.num_seeds, 2);
  EXPECT_EQ(r.num_refused, 1);
  ASSERT_EQ(r.num_opened_faces, 1);
  EXPECT_TRUE(hasFace(r, 0, Ijk(2, 1, 1)));
  EXPECT_EQ(r.num_cavities, 1);
}

// The shell tip of support_test's ShellTipOverACavityHangs: v = (2,2,2) not carvable, the seven
// other cells of the block [1,2]^3 are ghosts at tau 0, the rest of the 4^3 block is at 0.3.
// Merging all seven would leave the three lower faces of C(v) hanging, so dithering must refuse
// at least one opening, and must end support-free. The tip behaves like a carvable cell with
// walls: with C(v) carvable at tau 0.3 the DFS takes exactly the same decisions.
TEST(Dither, OpeningUnderAShellTipIsRefused) {
  const Ijk v(2, 2, 2);
  std::vector<Ijk> block;
  for (int i = 1; i <= 2; ++i)
    for (int j = 1; j <= 2; ++j)
      for (int k = 1; k <= 2; ++k)
        if (Ijk(i, j, k) != v) block.push_back(Ijk(i, j, k));
  std::vector<DitherResult> results;
  for (const bool v_carvable : {false, true}) {
    std::vector<Ijk> cells;
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j)
        for (int k = 0; k < 4; ++k)
          if (v_carvable || Ijk(i, j, k) != v) cells.push_back(Ijk(i, j, k));
    const auto grid = makeGrid(cells);
    std::vector<double> tau(grid->size(), 0.3);
    for (const Ijk& c : block) tau[size_t(grid->find(c))] = 0.0;
    results.push_back(dither(grid, tau, opts()));
    const DitherResult& r = results.back();
    SCOPED_TRACE(v_carvable ? "C(v) carvable" : "C(v) not carvable");
    checkResult(*grid, tau, r);
    EXPECT_GE(r.num_refused, 1);
    EXPECT_LT(r.num_opened_faces, 9);  // not the whole 7-cell cavity
    // Each lower edge of each lower face of C(v) keeps a present holder.
    for (int a = 0; a < 3; ++a)
      for (int t = 0; t < 2; ++t) {
        const int b = (a + 1 + t) % 3, c = 3 - a - b;
        Ijk h1 = v, h2 = v;
        h1[c] -= 1;  // F_a(v - e_c)
        h2[a] -= 1;  // F_c(v - e_a)
        EXPECT_TRUE(!hasFace(r, a, h1) || !hasFace(r, c, h2)) << "face " << a << " edge " << b;
      }
  }
  EXPECT_EQ(results[0].opened_faces, results[1].opened_faces);
  EXPECT_EQ(results[0].num_refused, results[1].num_refused);
  EXPECT_EQ(results[0].num_seeds, results[1].num_seeds);
}

// Cavity memory: cavities of iteration 1 whose cells all stay <= tau_min / 2 are kept with all
// their opened faces; one with a cell raised above tau_min / 2 is dissolved.
TEST(Dither, CavityMemoryKeepsEarlierCavities) {
  int differs_without_memory = 0;
  for (const unsigned seed : {21u, 22u, 23u, 24u}) {
    std::mt19937 rng(seed);
    const auto grid = randomGrid(&rng, 11, int(seed % 2));
    const auto tau1 = randomTau(&rng, *grid, 0);
    const DitherResult r1 = dither(grid, tau1, opts());
    ASSERT_GT(r1.num_cavities, 2);
    // Iteration 2: a new random field, but cavity cells get a new value below tau_min / 2,
    // except one cell of cavity 0, raised to 0.8 tau_min.
    std::vector<double> tau2 = randomTau(&rng, *grid, 0);
    std::uniform_real_distribution<double> u(0.0, 0.5 * kTauMin);
    int32_t raised = -1;
    for (size_t c = 0; c < grid->size(); ++c) {
      if (r1.cavity[c] < 0) continue;
      tau2[c] = u(rng);
      if (r1.cavity[c] == 0 && raised < 0) raised = int32_t(c);
    }
    tau2[size_t(raised)] = 0.8 * kTauMin;
    const DitherResult r2 = dither(grid, tau2, opts(), &r1);
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    checkResult(*grid, tau2, r2);
    EXPECT_EQ(r2.num_kept_cavities, r1.num_cavities - 1);
    EXPECT_EQ(r2.num_dropped_cavities, 1);
    EXPECT_EQ(r2.cavity[size_t(raised)], -1);
    const DitherResult fresh = dither(grid, tau2, opts());
    bool lost = false;
    for (const Face& f : r1.opened_faces) {
      const int32_t up = grid->find(f.v);
      if (r1.cavity[size_t(up)] == 0) continue;  // dissolved
      EXPECT_TRUE(hasFace(r2, f.axis, f.v));
      lost |= !hasFace(fresh, f.axis, f.v);
    }
    // Cells of one kept cavity stay in one cavity.
    for (size_t c = 0; c < grid->size(); ++c)
      for (size_t d = c + 1; d < grid->size() && r1.cavity[c] > 0; ++d)
        if (r1.cavity[d] == r1.cavity[c]) {
          EXPECT_EQ(r2.cavity[c], r2.cavity[d]);
        }
    differs_without_memory += lost;
    // keep_cavities = false ignores the memory.
    DitherOptions no_mem = opts();
    no_mem.keep_cavities = false;
    EXPECT_EQ(dither(grid, tau2, no_mem, &r1).opened_faces, fresh.opened_faces);
  }
  EXPECT_GT(differs_without_memory, 0);  // the memory actually changed something
}

TEST(Dither, MemoryOfAnotherGridThrows) {
  const auto g1 = boxGrid(3), g2 = boxGrid(4);
  const DitherResult r1 = dither(g1, std::vector<double>(g1->size(), 0.0), opts());
  EXPECT_THROW(dither(g2, std::vector<double>(g2->size(), 0.0), opts(), &r1), Error);
}

TEST(Dither, RelabelCavitiesRecomputesFacesAndCavitiesFromTheStructure) {
  // Row of three cells (ids 0, 1, 2) plus a lone cell (id 3); stale labels to start with.
  const auto grid = makeGrid({Ijk(0, 0, 0), Ijk(1, 0, 0), Ijk(2, 0, 0), Ijk(4, 2, 0)});
  DitherResult d;
  d.structure = Structure::uniform(grid, 0.2);
  d.cavity = {5, 5, 5, 5};
  d.opened_faces = {Face{2, Ijk(0, 0, 0)}};
  d.num_ghosts = 7;
  d.structure.off[0][1] = d.structure.off[1][0] = 0.0;  // face 0|1 opened
  d.structure.off[2][0] = 0.0;                          // 1|2 only half open: material 0.2
  relabelCavities(&d);
  EXPECT_EQ(d.opened_faces, (std::vector<Face>{Face{0, Ijk(1, 0, 0)}}));
  EXPECT_EQ(d.num_opened_faces, 1);
  EXPECT_EQ(d.cavity, (std::vector<int32_t>{0, 0, -1, -1}));
  EXPECT_EQ(d.num_cavities, 1);
  EXPECT_EQ(d.num_ghosts, 7);  // other fields are left alone
  d.structure.off[1][1] = 0.0;  // now 1|2 is open too: one cavity of three cells
  relabelCavities(&d);
  EXPECT_EQ(d.opened_faces, (std::vector<Face>{Face{0, Ijk(1, 0, 0)}, Face{0, Ijk(2, 0, 0)}}));
  EXPECT_EQ(d.cavity, (std::vector<int32_t>{0, 0, 0, -1}));
  EXPECT_EQ(d.num_cavities, 1);
}

TEST(Dither, RelabelCavitiesAgreesWithDither) {
  std::mt19937 rng(21);
  const auto grid = randomGrid(&rng, 9, 0);
  const auto tau = randomTau(&rng, *grid, 0);
  const DitherResult r = dither(grid, tau, opts());
  ASSERT_GT(r.num_cavities, 1);
  DitherResult d = r;
  relabelCavities(&d);
  EXPECT_EQ(d.opened_faces, r.opened_faces);
  EXPECT_EQ(d.num_opened_faces, r.num_opened_faces);
  EXPECT_EQ(d.cavity, r.cavity);
  EXPECT_EQ(d.num_cavities, r.num_cavities);
}

}  // namespace
}  // namespace sfcarve
