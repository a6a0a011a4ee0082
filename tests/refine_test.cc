// Tests of the post-dither refinement. Support is judged by the independent full checker
// isSupportFree(); energies by objectives.h on the whole structure (not refine's incremental
// sums); the hand-built cases derive the expected move from geometry, not from refine.
#include "sfcarve/optimize/refine.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <vector>

#include "sfcarve/optimize/dither.h"
#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/lattice/support.h"
#include "sfcarve/goals/spin_objective.h"
#include "sfcarve/goals/stand.h"
#include "test_grids.h"

namespace sfcarve {
namespace {

constexpr double kTauMin = 0.1;

using testing::makeGrid;

std::shared_ptr<CellGrid> randomGrid(std::mt19937* rng, int n, int shape) {
  return testing::randomGrid(rng, n, shape, Ijk(-3, 2, -1));
}

// Smooth tau field crossing seeds (< tau_min/2), non-seed ghosts and printable cells.
std::vector<double> randomTau(std::mt19937* rng, const CellGrid& g) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double p0 = 6 * u(*rng), p1 = 6 * u(*rng), noise = 0.3 * u(*rng);
  std::vector<double> tau(g.size());
  for (size_t c = 0; c < g.size(); ++c) {
    const Ijk& p = g.cells[c];
    const double s = std::sin(0.6 * p.x() + p0) * std::cos(0.45 * p.y() + p1) +
                     0.5 * std::sin(0.8 * p.z() + 0.3 * p.x()) + noise * (u(*rng) - 0.5);
    tau[c] = std::clamp(kTauMin * (0.7 + 1.8 * s), 0.0, 0.5);
  }
  return tau;
}

// Body = the union of the carvable cells plus a solid slab of extra mass (so the centre of
// mass is off the cells' centroid), world moments.
Moments bodyOf(const CellGrid& g, const Eigen::Vector3d& extra_lo = Eigen::Vector3d::Zero(),
               const Eigen::Vector3d& extra_hi = Eigen::Vector3d::Zero()) {
  Moments m;
  for (const Ijk& c : g.cells)
    m += boxMoments(g.geom, c.cast<double>(), c.cast<double>() + Eigen::Vector3d::Ones());
  if ((extra_hi - extra_lo).minCoeff() > 0) m += boxMoments(g.geom, extra_lo, extra_hi);
  return m;
}

RefineOptions opts() {
  RefineOptions o;
  o.tau_min = kTauMin;
  return o;
}

StandObjective standAt(const Eigen::Vector2d& target) { return StandObjective(target); }

// A dithered random structure on randomGrid(n, shape) and a body with extra mass on top (one
// draw from *rng for its height), for the randomized refine tests.
struct DitheredCase {
  std::shared_ptr<CellGrid> grid;
  std::vector<double> tau;  // the continuous walls that were dithered
  DitherOptions dopt;
  DitherResult dithered;
  Moments body;
};
DitheredCase ditheredCase(std::mt19937* rng, int n, int shape) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  DitheredCase c;
  c.grid = randomGrid(rng, n, shape);
  c.tau = randomTau(rng, *c.grid);
  c.dopt.tau_min = kTauMin;
  c.dithered = dither(c.grid, c.tau, c.dopt);
  const Eigen::Vector3d lo(-3, 2, 8), hi(3, 6 + 4 * u(*rng), 10);
  c.body = bodyOf(*c.grid, lo, hi);
  return c;
}

// goal 0: stand at a random target within 4 mm of the centre of mass `com`; goal 1: spin about
// a random point about 5 mm below it.
ObjectivePtr randomGoalSpec(int goal, const Eigen::Vector3d& com, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // The draws as the tests made them inline (same expressions, same order of evaluation).
  if (goal == 0)
    return std::make_shared<StandObjective>(com.head<2>() +
                                            Eigen::Vector2d(4 * u(*rng), 4 * u(*rng)));
  const Eigen::Vector3d spin_point = com + Eigen::Vector3d(u(*rng), u(*rng), -5.0);
  return std::make_shared<SpinObjective>("spin", spin_point, 2, SpinWeights{1.0, 1.0, 1.0});
}

// refine() with TBB limited to `threads`.
template <class S>
RefineResult refineWithThreads(int threads, const Moments& body, const Objective& spec, S* s,
                               const RefineOptions& o) {
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, threads);
  return refine(body, spec, s, o);
}

// Printable walls: every offset in [0, 1/2], 0 only on an opened face (both sides 0), else
// >= tau_min.
void expectPrintable(const Structure& s, double tau_min) {
  const CellGrid& g = *s.grid;
  for (size_t c = 0; c < g.size(); ++c) {
    if (!s.hasVoid(c)) continue;
    for (int k = 0; k < 6; ++k) {
      const double o = s.off[c][size_t(k)];
      EXPECT_LE(o, 0.5);
      if (o >= tau_min - 1e-12) continue;
      EXPECT_EQ(o, 0.0) << "cell " << c << " side " << k << ": wall thinner than tau_min";
      Ijk other = g.cells[c];
      other[k / 2] += (k & 1) ? 1 : -1;
      const int32_t d = g.find(other);
      ASSERT_GE(d, 0) << "cell " << c << " side " << k << ": void opened onto the shell";
      EXPECT_EQ(s.off[size_t(d)][size_t(k ^ 1)], 0.0) << "half-open face, cell " << c;
    }
  }
}

// Cavity labels consistent with the structure: an opened face joins two cells of one cavity,
// a cell is in a cavity iff it has an opened face.
void expectCavitiesConsistent(const DitherResult& d) {
  const CellGrid& g = *d.structure.grid;
  std::vector<int> opened(g.size(), 0);
  int64_t faces = 0;
  for (size_t c = 0; c < g.size(); ++c) {
    for (int a = 0; a < 3; ++a) {
      Ijk below = g.cells[c];
      below[a] -= 1;
      const int32_t b = g.find(below);
      if (b < 0 || d.structure.faceMaterial(a, g.cells[c]) > 0) continue;
      ++faces;
      ++opened[c];
      ++opened[size_t(b)];
      EXPECT_EQ(d.cavity[c], d.cavity[size_t(b)]);
      EXPECT_TRUE(std::find(d.opened_faces.begin(), d.opened_faces.end(),
                            Face{a, g.cells[c]}) != d.opened_faces.end());
    }
  }
  EXPECT_EQ(int64_t(d.opened_faces.size()), faces);
  EXPECT_EQ(d.num_opened_faces, faces);
  int32_t max_id = -1;
  for (size_t c = 0; c < g.size(); ++c) {
    EXPECT_EQ(d.cavity[c] >= 0, opened[c] > 0) << "cell " << c;
    max_id = std::max(max_id, d.cavity[c]);
  }
  EXPECT_EQ(d.num_cavities, int64_t(max_id) + 1);
}

TEST(Refine, OptionsValidation) {
  RefineOptions o;
  std::string err;
  EXPECT_TRUE(o.IsValid(&err));
  o.tau_min = 0.0;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_FALSE(err.empty());
  o = RefineOptions();
  o.min_void_width = -1.0;
  EXPECT_FALSE(o.IsValid(&err));
  o = RefineOptions();
  o.max_passes = 0;
  EXPECT_FALSE(o.IsValid(&err));
  o = RefineOptions();
  o.local_fraction = 1.5;
  EXPECT_FALSE(o.IsValid(&err));
  for (const double f : {-0.1, 1.0}) {
    o = RefineOptions();
    o.near_repeat_fraction = f;
    EXPECT_FALSE(o.IsValid(&err)) << f;
  }
  const auto g = makeGrid({Ijk(0, 0, 0)});
  Structure s = Structure::uniform(g, 0.3);
  EXPECT_THROW(refine(bodyOf(*g), standAt({0, 0}), &s, o), Error);
}

TEST(Refine, InputThatIsNotSupportFreeThrows) {
  // Three hollow cells around a shell cell, both lower faces of the notch opened: the shell
  // tip above hangs (see the support-refused test below for the geometry).
  const auto g = makeGrid({Ijk(0, 0, 0), Ijk(0, 1, 0), Ijk(1, 0, 0)});
  DitherResult d;
  d.structure = Structure::uniform(g, kTauMin);
  const int32_t c00 = g->find(Ijk(0, 0, 0)), c01 = g->find(Ijk(0, 1, 0)), c10 = g->find(Ijk(1, 0, 0));
  d.structure.off[size_t(c00)][3] = d.structure.off[size_t(c01)][2] = 0.0;  // F_1((0,1,0))
  d.structure.off[size_t(c00)][1] = d.structure.off[size_t(c10)][0] = 0.0;  // F_0((1,0,0))
  ASSERT_FALSE(isSupportFree(d.structure));
  try {
    refine(bodyOf(*g), standAt({0, 0}), &d, opts());
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput);
  }
}

// A column of three cells along u3 (cell 0 solid, cells 1 and 2 hollow with tau_min walls).
// The face between cells 1 and 2 lies at u3 = 2, above the body's centre of mass (u3 = 1.5 for
// the cells; the extra slab is centred on the column too). Putting the target on the far side
// of the centre of mass from that face makes opening it reduce the energy (removing mass on
// the side away from the target moves the com towards it); the opened column is a lattice box,
// which is support-free.
TEST(Refine, ProfitableOpeningIsTaken) {
  const auto g = makeGrid({Ijk(0, 0, 0), Ijk(0, 0, 1), Ijk(0, 0, 2)});
  const Moments body = bodyOf(*g);
  Structure s = Structure::uniform(g, kTauMin);
  s.setUniform(size_t(g->find(Ijk(0, 0, 0))), 0.5);
  ASSERT_TRUE(isSupportFree(s));
  const Eigen::Vector3d face_centre = g->geom.toWorld(Eigen::Vector3d(0.5, 0.5, 2.0));
  const Eigen::Vector3d com = (body - voidMoments(s)).centreOfMass();
  const Eigen::Vector2d target = com.head<2>() + 5.0 * (com - face_centre).head<2>();
  // Check the premise independently: opening that face lowers the energy.
  Structure opened = s;
  opened.off[size_t(g->find(Ijk(0, 0, 1)))][5] = 0.0;
  opened.off[size_t(g->find(Ijk(0, 0, 2)))][4] = 0.0;
  ASSERT_TRUE(isSupportFree(opened));
  ASSERT_LT(energy(body, opened, standAt(target)), energy(body, s, standAt(target)));

  RefineOptions o = opts();
  o.moves = {true, false, false, false, false};  // openings only
  const double before = energy(body, s, standAt(target));
  const RefineResult r = refine(body, standAt(target), &s, o);
  EXPECT_EQ(r.accepted[size_t(RefineMove::kOpenFace)], 1);
  EXPECT_EQ(s.faceMaterial(2, Ijk(0, 0, 2)), 0.0);
  EXPECT_TRUE(isSupportFree(s));
  EXPECT_NEAR(r.energy_before, before, 1e-12 * before);
  EXPECT_NEAR(r.energy_after, energy(body, s, standAt(target)), 1e-12 * before);
  EXPECT_LT(r.energy_after, before);
}

// Same column, target on the side of cell 2 (top): adding mass there (solidify cell 2) and
// removing it at the far end (hollow the solid cell 0) both move the com towards the target.
TEST(Refine, SolidifyNearSideHollowFarSide) {
  const auto g = makeGrid({Ijk(0, 0, 0), Ijk(0, 0, 1), Ijk(0, 0, 2)});
  const Moments body = bodyOf(*g);
  Structure s = Structure::uniform(g, kTauMin);
  const size_t c0 = size_t(g->find(Ijk(0, 0, 0))), c2 = size_t(g->find(Ijk(0, 0, 2)));
  s.setUniform(c0, 0.5);
  const Eigen::Vector3d top = cellCentre(g->geom, Ijk(0, 0, 2));
  const Eigen::Vector3d bottom = cellCentre(g->geom, Ijk(0, 0, 0));
  const Eigen::Vector2d target = top.head<2>() + 3.0 * (top - bottom).head<2>();
  RefineOptions o = opts();
  o.moves = {false, false, true, true, false};  // solidify and hollow only
  const RefineResult r = refine(body, standAt(target), &s, o);
  EXPECT_FALSE(s.hasVoid(c2));
  EXPECT_TRUE(s.hasVoid(c0));
  for (double v : s.off[c0]) EXPECT_EQ(v, kTauMin);
  EXPECT_GE(r.accepted[size_t(RefineMove::kSolidify)], 1);
  EXPECT_GE(r.accepted[size_t(RefineMove::kHollow)], 1);
  EXPECT_TRUE(isSupportFree(s));
}

// The L-shaped notch under a shell cell (support.h): cells (0,0,0), (0,1,0), (1,0,0) carvable,
// (1,1,0) not. With F_1((0,1,0)) opened, opening F_0((1,0,0)) too would leave the lower edge
// (v, e_2), v = (1,1,0), of the boundary face F_0(v) without a holder (its holders
// F_0(v - e_1) = F_0((1,0,0)) and F_1(v - e_0) = F_1((0,1,0)) would both be open): the shell
// cell above would hang. The target makes that opening profitable; refine must refuse it.
TEST(Refine, OpeningThatBreaksSupportIsRefused) {
  const auto g = makeGrid({Ijk(0, 0, 0), Ijk(0, 1, 0), Ijk(1, 0, 0)});
  const Moments body = bodyOf(*g);
  Structure s = Structure::uniform(g, kTauMin);
  const size_t c00 = size_t(g->find(Ijk(0, 0, 0))), c01 = size_t(g->find(Ijk(0, 1, 0))),
               c10 = size_t(g->find(Ijk(1, 0, 0)));
  s.off[c00][3] = s.off[c01][2] = 0.0;  // F_1((0,1,0)) open
  ASSERT_TRUE(isSupportFree(s));
  Structure both = s;
  both.off[c00][1] = both.off[c10][0] = 0.0;  // F_0((1,0,0)) too
  ASSERT_FALSE(isSupportFree(both));
  const Eigen::Vector3d face_centre = g->geom.toWorld(Eigen::Vector3d(1.0, 0.5, 0.5));
  const Eigen::Vector3d com = (body - voidMoments(s)).centreOfMass();
  const Eigen::Vector2d target = com.head<2>() + 5.0 * (com - face_centre).head<2>();
  ASSERT_LT(energy(body, both, standAt(target)), energy(body, s, standAt(target)));

  RefineOptions o = opts();
  o.moves = {true, false, false, false, false};
  const RefineResult r = refine(body, standAt(target), &s, o);
  EXPECT_GT(s.faceMaterial(0, Ijk(1, 0, 0)), 0.0);
  EXPECT_EQ(s.faceMaterial(1, Ijk(0, 1, 0)), 0.0);
  EXPECT_GE(r.refused_support[size_t(RefineMove::kOpenFace)], 1);
  EXPECT_EQ(r.accepted[size_t(RefineMove::kOpenFace)], 0);
  EXPECT_TRUE(isSupportFree(s));
  EXPECT_LE(r.energy_after, r.energy_before);
}

// The compound move "open all, repair" on the L-shaped notch of the previous test, the other
// way round: F_0((1,0,0)) open, F_1((0,1,0)) closed. Exactly one of the two must be present
// (they are the two holders of the boundary edge under the shell cell (1,1,0)), so with
// openings and closings only there are two support-free states: the current one and the
// swap (F_1 open, F_0 closed). The extra mass and the target are placed so that opening F_1
// alone would lower the energy (refused by support), closing F_0 alone would raise it (so no
// single move applies), and the swap lowers it: refine must end in the swap, and without
// compound rounds must leave the structure unchanged.
TEST(Refine, CompoundSwapOfHoldersIsTakenWhereSingleMovesAreStuck) {
  const auto g = makeGrid({Ijk(0, 0, 0), Ijk(0, 1, 0), Ijk(1, 0, 0)});
  const size_t c00 = size_t(g->find(Ijk(0, 0, 0))), c01 = size_t(g->find(Ijk(0, 1, 0))),
               c10 = size_t(g->find(Ijk(1, 0, 0)));
  // p: centre of F_1((0,1,0)) (opened by the swap), q: centre of F_0((1,0,0)) (closed by it).
  const Eigen::Vector3d p = g->geom.toWorld(Eigen::Vector3d(0.5, 1.0, 0.5));
  const Eigen::Vector3d q = g->geom.toWorld(Eigen::Vector3d(1.0, 0.5, 0.5));
  // Extra mass far beyond q in the direction q - p (lattice direction (0.5, -0.5, 0)), so that
  // the centre of mass lies beyond q; the target is further along that direction.
  const Moments body = bodyOf(*g, Eigen::Vector3d(5, -6, 0), Eigen::Vector3d(8, -3, 1));
  const Eigen::Vector2d w = (q - p).head<2>().normalized();
  Structure s = Structure::uniform(g, kTauMin);
  s.off[c00][1] = s.off[c10][0] = 0.0;  // F_0((1,0,0)) open
  ASSERT_TRUE(isSupportFree(s));
  const Eigen::Vector3d com = (body - voidMoments(s)).centreOfMass();
  ASSERT_LT((q - com).head<2>().dot(w), 0.0) << "premise: com beyond q";
  const StandObjective spec = standAt(com.head<2>() + 3.0 * w);
  Structure open_f1 = s, closed_f0 = s, swapped = s;
  open_f1.off[c00][3] = open_f1.off[c01][2] = 0.0;
  closed_f0.off[c00][1] = closed_f0.off[c10][0] = kTauMin;
  swapped.off[c00][3] = swapped.off[c01][2] = 0.0;
  swapped.off[c00][1] = swapped.off[c10][0] = kTauMin;
  ASSERT_FALSE(isSupportFree(open_f1));
  ASSERT_TRUE(isSupportFree(closed_f0));
  ASSERT_TRUE(isSupportFree(swapped));
  const double e0 = energy(body, s, spec);
  ASSERT_LT(energy(body, open_f1, spec), e0);
  ASSERT_GT(energy(body, closed_f0, spec), e0);
  ASSERT_LT(energy(body, swapped, spec), e0);

  RefineOptions o = opts();
  o.moves = {true, true, false, false, false};  // openings and closings only
  o.compound_rounds = 0;
  Structure single = s;
  const RefineResult r0 = refine(body, spec, &single, o);
  EXPECT_EQ(single.off, s.off) << "single moves should be stuck";
  EXPECT_GE(r0.refused_support[size_t(RefineMove::kOpenFace)], 1);

  o.compound_rounds = 2;
  const RefineResult r = refine(body, spec, &s, o);
  EXPECT_TRUE(isSupportFree(s));
  EXPECT_EQ(s.off, swapped.off);
  EXPECT_GE(r.compound_accepted, 1);
  EXPECT_NEAR(r.energy_after, energy(body, swapped, spec), 1e-12 * e0);
  expectPrintable(s, kTauMin);
}

// Dithered random structures, stand and spin goals: refine ends support-free (independent
// checker), printable, never raises the energy (nor ends above single moves alone, i.e.
// compound rounds never hurt), keeps the cavity bookkeeping consistent (and
// usable as the memory of the next dithering), respects the minimum void width, and is the
// same at 1 and 2 threads.
TEST(Refine, RandomDitheredStructuresStaySupportFreeAndImprove) {
  int64_t accepted = 0, refused = 0, improved = 0, runs = 0, compound_accepted = 0;
  std::array<int64_t, kNumRefineMoves> per_kind{};
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u}) {
    std::mt19937 rng(seed);
    const DitheredCase dc = ditheredCase(&rng, 9 + int(seed % 4), int(seed % 2));
    const auto& grid = dc.grid;
    const auto& tau = dc.tau;
    const DitherOptions& dopt = dc.dopt;
    const DitherResult& dithered = dc.dithered;
    ASSERT_TRUE(isSupportFree(dithered.structure));
    const Moments& body = dc.body;
    const Eigen::Vector3d com = body.centreOfMass();
    for (const int goal : {0, 1}) {
      SCOPED_TRACE(::testing::Message() << "seed " << seed << " goal " << goal);
      const ObjectivePtr spec_ptr = randomGoalSpec(goal, com, &rng);
      const Objective& spec = *spec_ptr;
      RefineOptions o = opts();
      o.min_void_width = 0.9;  // capped at 1 - 2 tau_min: every touched box is >= 0.8 wide
      DitherResult d = dithered;
      const double before = energy(body, d.structure, spec);
      const RefineResult r = refineWithThreads(1, body, spec, &d, o);
      DitherResult d2 = dithered;
      refineWithThreads(2, body, spec, &d2, o);
      EXPECT_EQ(d.structure.off, d2.structure.off) << "thread count changed the result";
      {  // compound rounds only ever lower the single-move result
        RefineOptions o0 = o;
        o0.compound_rounds = 0;
        Structure s0 = dithered.structure;
        refine(body, spec, &s0, o0);
        const double single = energy(body, s0, spec);
        EXPECT_LE(energy(body, d.structure, spec), single + 1e-12 * std::max(1.0, single));
      }
      compound_accepted += r.compound_accepted;
      std::vector<Face> bad;
      EXPECT_TRUE(isSupportFree(d.structure, &bad)) << bad.size() << " unsupported faces";
      const double after = energy(body, d.structure, spec);
      EXPECT_LE(after, before);
      EXPECT_NEAR(r.energy_before, before, 1e-9 * std::max(1.0, before));
      EXPECT_NEAR(r.energy_after, after, 1e-9 * std::max(1.0, before));
      expectPrintable(d.structure, kTauMin);
      expectCavitiesConsistent(d);
      for (size_t c = 0; c < grid->size(); ++c) {
        if (d.structure.off[c] == dithered.structure.off[c] || !d.structure.hasVoid(c)) continue;
        const auto& off = d.structure.off[c];
        for (int a = 0; a < 3; ++a)
          EXPECT_GE(1.0 - off[size_t(2 * a)] - off[size_t(2 * a + 1)], 1.0 - 2 * kTauMin - 1e-9);
      }
      // Usable as the cavity memory of the next dithering.
      const DitherResult next = dither(grid, tau, dopt, &d);
      EXPECT_TRUE(isSupportFree(next.structure));
      accepted += r.moves_accepted;
      for (int k = 0; k < kNumRefineMoves; ++k) {
        refused += r.refused_support[size_t(k)];
        per_kind[size_t(k)] += r.accepted[size_t(k)];
      }
      improved += after < before;
      ++runs;
    }
  }
  // The cases exercised the search: most runs improved, some moves were refused by support,
  // and openings, closings/solidifications and hollowings all occurred.
  EXPECT_GE(improved, runs - 2);
  EXPECT_GT(accepted, 100);
  EXPECT_GT(refused, 10);
  EXPECT_GT(per_kind[size_t(RefineMove::kOpenFace)], 0);
  EXPECT_GT(per_kind[size_t(RefineMove::kHollow)], 0);
  EXPECT_GT(per_kind[size_t(RefineMove::kSolidify)] + per_kind[size_t(RefineMove::kCloseFace)], 0);
  EXPECT_GT(compound_accepted, 0) << "no compound round paid on any random case";
}

// Local passes (only the cells changed by the last pass rescored) against full rescans on every
// pass, on dithered random structures, stand and spin goals. local_fraction 1 makes every pass
// after an improving one local (the most local search). Each result is support-free, the same
// at 1 and 2 threads, ends where no single move applies (a further single-move refine with
// full passes accepts nothing), and its energy is within 5 % (or 1e-6 of the starting energy)
// of the full-rescan result (the two searches apply moves in different orders, so neither is
// always lower).
TEST(Refine, LocalPassesMatchFullRescans) {
  int64_t local_passes = 0, local_lower_or_equal = 0, runs = 0;
  for (const unsigned seed : {11u, 12u, 13u, 14u, 15u, 16u}) {
    std::mt19937 rng(seed);
    const DitheredCase dc = ditheredCase(&rng, 10 + int(seed % 3), int(seed % 2));
    const DitherResult& dithered = dc.dithered;
    ASSERT_TRUE(isSupportFree(dithered.structure));
    const Moments& body = dc.body;
    const Eigen::Vector3d com = body.centreOfMass();
    for (const int goal : {0, 1}) {
      SCOPED_TRACE(::testing::Message() << "seed " << seed << " goal " << goal);
      const ObjectivePtr spec_ptr = randomGoalSpec(goal, com, &rng);
      const Objective& spec = *spec_ptr;
      RefineOptions full = opts();
      full.local_passes = false;
      RefineOptions local = opts();
      local.local_fraction = 1.0;
      Structure s_full = dithered.structure;
      const RefineResult r_full = refine(body, spec, &s_full, full);
      EXPECT_EQ(r_full.local_passes, 0);
      Structure s1 = dithered.structure, s2 = dithered.structure;
      const RefineResult r1 = refineWithThreads(1, body, spec, &s1, local);
      refineWithThreads(2, body, spec, &s2, local);
      EXPECT_EQ(s1.off, s2.off) << "thread count changed the local-pass result";
      EXPECT_TRUE(isSupportFree(s1));
      expectPrintable(s1, kTauMin);
      EXPECT_EQ(r1.passes, r1.full_passes + r1.local_passes);
      local_passes += r1.local_passes;
      const double e_full = energy(body, s_full, spec), e_local = energy(body, s1, spec);
      const double e0 = energy(body, dithered.structure, spec);
      EXPECT_LE(e_local, e0);
      // Near zero energy (a stand target reached) the ratio means nothing: 1e-6 of the start.
      EXPECT_LE(e_local, e_full * 1.05 + 1e-6 * e0);
      local_lower_or_equal += e_local <= e_full;
      ++runs;
      RefineOptions check = full;
      check.compound_rounds = 0;
      Structure s3 = s1;
      const RefineResult r3 = refine(body, spec, &s3, check);
      EXPECT_EQ(r3.moves_accepted, 0) << "a single move still applied after local passes";
      EXPECT_EQ(r3.passes, 1);
    }
  }
  EXPECT_GT(local_passes, 0) << "no local pass ran";
  std::printf("local <= full on %lld of %lld runs\n", (long long)local_lower_or_equal,
              (long long)runs);
}

// RefineHistory (the carve iterations): a history never changes the result; refining the same
// input again with the history skips exactly the round the first call rejected (and runs the
// rounds it accepted); another spec clears the history (nothing skipped, same result as
// without a history).
TEST(Refine, HistorySkipsOnlyRepeatedRejectedRounds) {
  int64_t skipped = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    std::mt19937 rng(seed);
    const DitheredCase dc = ditheredCase(&rng, 9 + int(seed % 4), int(seed % 2));
    const Structure& input = dc.dithered.structure;
    const Eigen::Vector3d com = dc.body.centreOfMass();
    const ObjectivePtr spec_ptr = randomGoalSpec(0, com, &rng);
    const Objective& spec = *spec_ptr;
    const ObjectivePtr other_ptr = randomGoalSpec(0, com, &rng);
    const Objective& other = *other_ptr;
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    RefineOptions o = opts();
    o.near_repeat_fraction = 0.0;  // exact repeats only (near repeats: the next test)
    Structure plain = input, plain_other = input;
    const RefineResult r0 = refine(dc.body, spec, &plain, o);
    refine(dc.body, other, &plain_other, o);
    RefineHistory history;
    Structure s1 = input, s2 = input, s3 = input;
    const RefineResult r1 = refine(dc.body, spec, &s1, o, &history);
    EXPECT_EQ(s1.off, plain.off);
    EXPECT_EQ(r1.compound_skipped, 0);
    EXPECT_EQ(r1.compound_tried, r0.compound_tried);
    const RefineResult r2 = refine(dc.body, spec, &s2, o, &history);
    EXPECT_EQ(s2.off, plain.off) << "the history changed the result";
    const bool rejected = r1.compound_tried > r1.compound_accepted;
    EXPECT_EQ(r2.compound_skipped, rejected ? 1 : 0);
    EXPECT_EQ(r2.compound_skipped_cells, rejected ? 0 : -1);  // an exact repeat
    EXPECT_EQ(r2.compound_tried, r1.compound_accepted);
    EXPECT_EQ(r2.compound_accepted, r1.compound_accepted);
    skipped += r2.compound_skipped;
    const RefineResult r3 = refine(dc.body, other, &s3, o, &history);
    EXPECT_EQ(r3.compound_skipped, 0) << "a history of another spec was used";
    EXPECT_EQ(s3.off, plain_other.off);
  }
  EXPECT_GT(skipped, 0) << "no case rejected a round: the skip was not exercised";
}

// Near repeats (RefineOptions::near_repeat_fraction): after a call whose round was rejected, a
// call on an input one wall different (so its round input differs from the remembered one in
// a few cells) skips its round when the fraction allows that many cells, and gives the
// single-move result; with the fraction 0 it tries the round and gives the plain result.
TEST(Refine, HistorySkipsNearRepeatsOfRejectedRounds) {
  int exercised = 0;
  for (const unsigned seed : {7u, 11u}) {  // 11 rejects its first round, 7 keeps one of two
    std::mt19937 rng(seed);
    const DitheredCase dc = ditheredCase(&rng, 9 + int(seed % 4), int(seed % 2));
    const Structure& input = dc.dithered.structure;
    const ObjectivePtr spec_ptr = randomGoalSpec(0, dc.body.centreOfMass(), &rng);
    const Objective& spec = *spec_ptr;
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    // The changed input: one wall of a hollow cell thicker by 0.01 (presence, hence support,
    // unchanged).
    Structure changed = input;
    bool have = false;
    for (size_t c = 0; c < changed.off.size() && !have; ++c) {
      FaceOffsets& o = changed.off[c];
      if (!changed.hasVoid(c)) continue;
      for (int k = 0; k < 6 && !have; ++k)
        if (o[size_t(k)] > kTauMin && o[size_t(k)] + o[size_t(k ^ 1)] + 0.01 < 0.9) {
          o[size_t(k)] += 0.01;
          have = true;
        }
    }
    ASSERT_TRUE(have);
    ASSERT_TRUE(isSupportFree(changed));
    RefineOptions exact = opts(), near = opts(), single = opts();
    exact.near_repeat_fraction = 0.0;
    near.near_repeat_fraction = 0.5;
    single.compound_rounds = 0;
    Structure plain = changed, greedy = changed;
    const RefineResult rp = refine(dc.body, spec, &plain, exact);
    refine(dc.body, spec, &greedy, single);
    for (const RefineOptions* o : {&exact, &near}) {
      RefineHistory history;
      Structure first = input, second = changed;
      const RefineResult r1 = refine(dc.body, spec, &first, *o, &history);
      // Only where the first round was rejected: the remembered input is then the single-move
      // result of `input`, a few cells from that of `changed`.
      if (r1.compound_tried != 1 || r1.compound_accepted != 0) break;
      const RefineResult r2 = refine(dc.body, spec, &second, *o, &history);
      EXPECT_TRUE(isSupportFree(second));
      if (o == &exact) {
        // Skipped only if the single moves made it an exact repeat: the plain result either way.
        EXPECT_EQ(second.off, plain.off) << "the history changed the result at fraction 0";
        EXPECT_EQ(r2.compound_tried + r2.compound_skipped, rp.compound_tried + rp.compound_skipped);
      } else {
        EXPECT_EQ(r2.compound_skipped, 1) << "the near repeat was not skipped";
        EXPECT_GT(r2.compound_skipped_cells, 0);  // not an exact repeat
        EXPECT_LE(r2.compound_skipped_cells, int64_t(second.off.size() / 2));
        EXPECT_EQ(r2.compound_tried, 0);
        EXPECT_EQ(second.off, greedy.off);
        EXPECT_LE(r2.energy_after, r2.energy_before);
        ++exercised;
      }
    }
  }
  EXPECT_GT(exercised, 0) << "no case rejected a round: the near repeat was not exercised";
}

// A structure already at zero energy is left alone: two solid cells with the target under
// their centre of mass; every single move (hollowing one cell) moves the com off the target.
TEST(Refine, NothingToDoLeavesStructureUnchanged) {
  const auto g = makeGrid({Ijk(0, 0, 0), Ijk(1, 0, 0)});
  const Moments body = bodyOf(*g);
  const Structure s0 = Structure::uniform(g, 0.5);
  Structure s = s0;
  const Eigen::Vector2d target = body.centreOfMass().head<2>();
  const RefineResult r = refine(body, standAt(target), &s, opts());
  EXPECT_EQ(s.off, s0.off);
  EXPECT_EQ(r.moves_accepted, 0);
  EXPECT_EQ(r.energy_after, r.energy_before);
}

}  // namespace
}  // namespace sfcarve
