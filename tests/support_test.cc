// Tests of the exact support rule (docs/method.md section 8): the full checker isSupportFree() and
// the incremental SupportState. Expected results of the hand-built cases are derived from the
// rule in the comments, not from the code.
#include "sfcarve/lattice/support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "sfcarve/core/error.h"
#include "test_grids.h"

namespace sfcarve {
namespace {

using testing::makeGrid;

// All cells of [lo, lo + n)^3, minus `except`.
std::shared_ptr<CellGrid> boxGrid(int n, const Ijk& lo = Ijk::Zero(),
                                  const std::vector<Ijk>& except = {}) {
  std::vector<Ijk> cells;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        const Ijk c = lo + Ijk(i, j, k);
        if (std::find(except.begin(), except.end(), c) == except.end()) cells.push_back(c);
      }
  return makeGrid(cells);
}

// Random blob: each cell of an n^3 box kept with probability p; box starts at a negative corner
// so that box_lo != 0 is exercised. Its boundary is irregular (holes and bumps), so boundary
// faces (one carvable side) occur in every orientation.
std::shared_ptr<CellGrid> randomGrid(std::mt19937* rng, int n, double p) {
  std::bernoulli_distribution keep(p);
  std::vector<Ijk> cells;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        if (keep(*rng)) cells.push_back(Ijk(i - 3, j + 2, k - 1));
  return makeGrid(cells);
}

// Lattice-approximated ball: cells whose centre lies inside radius r (in lattice index space),
// each dropped with probability `hole` (non-carvable cells inside the ball).
std::shared_ptr<CellGrid> ballGrid(std::mt19937* rng, double r, double hole) {
  std::bernoulli_distribution drop(hole);
  std::vector<Ijk> cells;
  const int m = int(r) + 1;
  for (int i = -m; i < m; ++i)
    for (int j = -m; j < m; ++j)
      for (int k = -m; k < m; ++k) {
        const double x = i + 0.5, y = j + 0.5, z = k + 0.5;
        if (x * x + y * y + z * z < r * r && !(hole > 0.0 && drop(*rng)))
          cells.push_back(Ijk(i, j, k));
      }
  return makeGrid(cells);
}

// Exactly one side of F_axis(v) is carvable.
bool isBoundary(const CellGrid& g, const Face& f) {
  Ijk below = f.v;
  below[f.axis] -= 1;
  return g.carvable(f.v) != g.carvable(below);
}

// Opens face F_axis(v) in s: offset 0 on both sides.
void openFace(Structure* s, int axis, const Ijk& v) {
  Ijk below = v;
  below[axis] -= 1;
  const int32_t ca = s->grid->find(v), cb = s->grid->find(below);
  ASSERT_GE(ca, 0);
  ASSERT_GE(cb, 0);
  s->off[size_t(ca)][2 * axis] = 0.0;
  s->off[size_t(cb)][2 * axis + 1] = 0.0;
}

bool contains(const std::vector<Face>& faces, int axis, const Ijk& v) {
  return std::find(faces.begin(), faces.end(), Face{axis, v}) != faces.end();
}

std::vector<int32_t> interiorSlots(const SupportState& st) {
  std::vector<int32_t> out;
  for (size_t c = 0; c < st.grid().size(); ++c)
    for (int a = 0; a < 3; ++a)
      if (st.slot(Face{a, st.grid().cells[c]}) >= 0) out.push_back(int32_t(3 * c + a));
  return out;
}

// A random grid's support state (every face present, tau 0.2) and random interior slots of it.
struct RandomState {
  explicit RandomState(unsigned seed)
      : rng(seed),
        grid(randomGrid(&rng, 8, 0.8)),
        st(Structure::uniform(grid, 0.2)),
        slots(interiorSlots(st)),
        pick(0, slots.size() - 1) {}
  int32_t anySlot() { return slots[pick(rng)]; }

  std::mt19937 rng;
  std::shared_ptr<CellGrid> grid;
  SupportState st;
  std::vector<int32_t> slots;
  std::uniform_int_distribution<size_t> pick;
};

// Every face present (uniform tau > 0, solid): every face is supported by induction on i+j+k
// (its holders are present, lower, and supported; the induction bottoms out at shell faces), on
// any cell set: box, ball, irregular blob, ball with non-carvable holes.
TEST(Support, UniformAndSolidStructuresAreSupportFree) {
  std::mt19937 rng(7);
  for (const auto& grid : {boxGrid(5), ballGrid(&rng, 5.3, 0.0), ballGrid(&rng, 6.1, 0.1),
                           randomGrid(&rng, 9, 0.7), randomGrid(&rng, 7, 0.95)}) {
    for (const double tau : {0.5, 0.2, 0.01}) {
      const Structure s = Structure::uniform(grid, tau);
      std::vector<Face> bad{Face{}};
      EXPECT_TRUE(isSupportFree(s, &bad)) << "tau " << tau;
      EXPECT_TRUE(bad.empty());
      const SupportState st(s);
      EXPECT_TRUE(st.allSupported()) << "tau " << tau;
    }
  }
}

// tau = 0 everywhere: every interior face is absent, the carvable set is one cavity.
// Box [0,5)^3: the cavity is a rhombohedron. Its floor faces F_a(v), v_a = 0, have holders
// F_c(v - e_a), F_b(v - e_a) with no carvable side (shell): supported. A ceiling face F_a(v),
// v_a = 5, has its edge (v, e_b) held by the coplanar ceiling F_a(v - e_c), and so on down to
// v_c = 0, where F_a(v - e_c) has no carvable side: supported. So the box is support-free.
// Ball: the top of the cavity is a staircase of non-carvable cells whose lowest vertex points
// down into the void (what a "grounded edge" shortcut missed): their lower faces hang.
TEST(Support, EmptyBoxIsSupportFreeEmptyBallIsNot) {
  const Structure box = Structure::uniform(boxGrid(5, Ijk(-2, 1, 0)), 0.0);
  EXPECT_TRUE(isSupportFree(box));
  EXPECT_TRUE(SupportState(box).allSupported());

  std::mt19937 rng(3);
  const Structure ball = Structure::uniform(ballGrid(&rng, 5.3, 0.0), 0.0);
  std::vector<Face> bad;
  EXPECT_FALSE(isSupportFree(ball, &bad));
  ASSERT_FALSE(bad.empty());
  for (const Face& f : bad) EXPECT_TRUE(isBoundary(*ball.grid, f));  // interior faces are absent
  // At least one hanging face is the lower face of a non-carvable tip cell.
  EXPECT_TRUE(std::any_of(bad.begin(), bad.end(),
                          [&](const Face& f) { return !ball.grid->carvable(f.v); }));
  EXPECT_EQ(SupportState(ball).unsupportedFaces(), bad);
}

// THE "GROUNDED EDGE" BUG. v = (2,2,2) is not carvable (4^3 block minus v). The seven
// other cells of the 2x2x2 block [1,2]^3 are carvable: the three lower neighbours C(v - e_a) and
// the cells below them. The lower faces of C(v) are F_a(v), between C(v - e_a) and C(v); the
// lower edge (v, e_b) of F_a(v) is held only by F_a(v - e_c) (between C(v - e_a - e_c) and
// C(v - e_c)) or F_c(v - e_a) (between C(v - e_a - e_c) and C(v - e_a)) -- all inside the block.
//   (a) walls present (no opening): every holder present -> support-free.
//   (b) one straight merge, F_1(1,2,2) between C(v - e0 - e1) and C(v - e0): it is one holder of
//       edges (v, e2) of F_0(v) and (v, e0) of F_1(v) -- whose other holders F_0(v - e1) and
//       F_1(v - e2) stay -> support-free.
//   (c) all nine faces between the seven cells opened (one cavity): every holder of every lower
//       edge of C(v) is open, C(v) is a tip hanging over the void: exactly F_0(v), F_1(v),
//       F_2(v) are unsupported (every other face bordering the cavity has a holder outside it).
//       A "grounded edge" rule accepted this (because C(v) is not carvable).
// The same sets come out when C(v) is a carvable cell with material (tau 0.2).
TEST(Support, ShellTipOverACavityHangs) {
  const Ijk v(2, 2, 2);
  std::vector<Ijk> block;
  for (int i = 1; i <= 2; ++i)
    for (int j = 1; j <= 2; ++j)
      for (int k = 1; k <= 2; ++k)
        if (Ijk(i, j, k) != v) block.push_back(Ijk(i, j, k));
  ASSERT_EQ(block.size(), 7u);
  for (const bool v_carvable : {false, true}) {
    SCOPED_TRACE(v_carvable ? "C(v) carvable" : "C(v) not carvable");
    const auto grid = v_carvable ? boxGrid(4) : boxGrid(4, Ijk::Zero(), {v});
    ASSERT_EQ(grid->carvable(v), v_carvable);
    Structure s = Structure::uniform(grid, 0.2);
    EXPECT_TRUE(isSupportFree(s));  // (a)
    openFace(&s, 1, Ijk(1, 2, 2));
    EXPECT_TRUE(isSupportFree(s));  // (b)
    EXPECT_TRUE(SupportState(s).allSupported());

    std::vector<Face> nine;
    for (const Ijk& c : block)
      for (int a = 0; a < 3; ++a) {
        Ijk below = c;
        below[a] -= 1;
        if (std::find(block.begin(), block.end(), below) != block.end()) nine.push_back({a, c});
      }
    ASSERT_EQ(nine.size(), 9u);
    for (const Face& f : nine) openFace(&s, f.axis, f.v);
    std::vector<Face> bad;
    EXPECT_FALSE(isSupportFree(s, &bad));  // (c)
    ASSERT_EQ(bad.size(), 3u);
    for (int a = 0; a < 3; ++a) {
      EXPECT_TRUE(contains(bad, a, v));
      EXPECT_EQ(isBoundary(*grid, Face{a, v}), !v_carvable);
    }
    EXPECT_EQ(SupportState(s).unsupportedFaces(), bad);

    // Incrementally: from walls present, opening the nine faces at once is refused; opening
    // them one by one, some step is refused, and the state stays support-free throughout.
    SupportState inc(Structure::uniform(grid, 0.2));
    std::vector<int32_t> slots;
    for (const Face& f : nine) slots.push_back(inc.slot(f));
    EXPECT_FALSE(inc.tryOpen(slots));
    for (const int32_t sl : slots) EXPECT_TRUE(inc.present(sl));
    int refused = 0;
    for (const int32_t sl : slots) refused += !inc.tryOpen({sl});
    EXPECT_GT(refused, 0);
    EXPECT_TRUE(inc.allSupported());
    Structure out = Structure::uniform(grid, 0.2);
    inc.applyOpenings(&out);
    EXPECT_TRUE(isSupportFree(out));
    if (!v_carvable) {  // the tip's faces are tracked as boundary faces
      for (int a = 0; a < 3; ++a) {
        const int32_t sl = inc.trackedSlot(Face{a, v});
        ASSERT_GE(sl, 0);
        EXPECT_EQ(inc.slot(Face{a, v}), -1);
        EXPECT_FALSE(inc.interior(sl));
        EXPECT_TRUE(inc.present(sl) && inc.supported(sl));
        EXPECT_EQ(inc.face(sl), (Face{a, v}));
      }
      EXPECT_THROW(inc.tryOpen({inc.trackedSlot(Face{0, v})}), Error);
    }
  }
}

// L-shaped notch in a 4^3 block. Cells X = (1,1,1), Y = X + e0, Z = X + e2 are merged (faces
// X|Y = F_0(2,1,1) and X|Z = F_2(1,1,2) open); the notch cell W = X + e0 + e2 = (2,1,2) is not.
// Around the edge E = ((2,1,2), e1) lie X, Y, Z, W: it is not grounded. The two walls of W that
// contain E as a lower edge, W|Z = F_0(2,1,2) and W|Y = F_2(2,1,2), can only be held at E by
// F_0(2,1,1) or F_2(1,1,2) -- both open. So exactly those two walls hang on an edge (every other
// edge has at most one non-holding face among its two holders).
TEST(Support, LShapedNotchHangsOnAnEdge) {
  const auto grid = boxGrid(4);
  Structure s = Structure::uniform(grid, 0.2);
  openFace(&s, 0, Ijk(2, 1, 1));
  EXPECT_TRUE(isSupportFree(s));  // a straight 2-cell merge is fine
  openFace(&s, 2, Ijk(1, 1, 2));
  std::vector<Face> bad;
  EXPECT_FALSE(isSupportFree(s, &bad));
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_TRUE(contains(bad, 0, Ijk(2, 1, 2)));
  EXPECT_TRUE(contains(bad, 2, Ijk(2, 1, 2)));

  const SupportState st(s);
  EXPECT_EQ(st.numUnsupported(), 2);
  EXPECT_EQ(st.unsupportedFaces(), bad);
}

// Same L, but W is not carvable (shell). A "grounded edge" rule called E grounded, the walls of
// W shell faces, so it accepted this; but W's material overhangs the L cavity along E exactly
// as a carvable W would: W|Z = F_0(2,1,2) and W|Y = F_2(2,1,2) are now boundary faces whose
// lower edge E is held only by F_0(2,1,1) or F_2(1,1,2), both open -> the same two faces hang.
// (W's third lower face F_1(2,1,2) keeps its holders F_1(2,1,1) and F_1(1,1,2).)
TEST(Support, LShapedNotchUnderAShellCellHangsToo) {
  const auto grid = boxGrid(4, Ijk::Zero(), {Ijk(2, 1, 2)});
  Structure s = Structure::uniform(grid, 0.2);
  openFace(&s, 0, Ijk(2, 1, 1));
  EXPECT_TRUE(isSupportFree(s));
  openFace(&s, 2, Ijk(1, 1, 2));
  std::vector<Face> bad;
  EXPECT_FALSE(isSupportFree(s, &bad));
  ASSERT_EQ(bad.size(), 2u);
  EXPECT_TRUE(contains(bad, 0, Ijk(2, 1, 2)));
  EXPECT_TRUE(contains(bad, 2, Ijk(2, 1, 2)));
  const SupportState st(s);
  EXPECT_EQ(st.numUnsupported(), 2);
  EXPECT_EQ(st.unsupportedFaces(), bad);
}

// A wall hanging from its lowest vertex. G = F_0(p), p = (2,2,2), between (1,2,2) and W = p.
// Its lower edge (p, e1) is held only by F_0(p - e2) = F_0(2,2,1) or F_2(p - e0) = F_2(1,2,2);
// its lower edge (p, e2) only by F_0(p - e1) = F_0(2,1,2) or F_1(p - e0) = F_1(1,2,2). All four
// are opened (cells (1,2,1),(2,2,1),(1,2,2),(1,1,2),(2,1,2) form one cavity), so G touches
// supported material below only at its lowest vertex p, through F_0(p - e1 - e2) = F_0(2,1,1)
// whose highest vertex is p. The rule must reject it (a point holds nothing).
TEST(Support, WallHangingFromAVertexIsUnsupported) {
  const auto grid = boxGrid(4);
  Structure s = Structure::uniform(grid, 0.2);
  openFace(&s, 0, Ijk(2, 2, 1));
  openFace(&s, 2, Ijk(1, 2, 2));
  openFace(&s, 0, Ijk(2, 1, 2));
  openFace(&s, 1, Ijk(1, 2, 2));
  std::vector<Face> bad;
  EXPECT_FALSE(isSupportFree(s, &bad));
  EXPECT_TRUE(contains(bad, 0, Ijk(2, 2, 2)));
  EXPECT_FALSE(contains(bad, 0, Ijk(2, 1, 1)));  // the vertex contact itself is fine
  const SupportState st(s);
  const int32_t contact = st.slot(Face{0, Ijk(2, 1, 1)});
  ASSERT_GE(contact, 0);
  EXPECT_TRUE(st.present(contact) && st.supported(contact));
  EXPECT_EQ(st.unsupportedFaces(), bad);

  // Incrementally, from the solid state, opening the whole cavity at once is refused.
  SupportState inc(Structure::uniform(grid, 0.2));
  const std::vector<int32_t> slots = {
      inc.slot(Face{0, Ijk(2, 2, 1)}), inc.slot(Face{2, Ijk(1, 2, 2)}),
      inc.slot(Face{0, Ijk(2, 1, 2)}), inc.slot(Face{1, Ijk(1, 2, 2)})};
  EXPECT_FALSE(inc.tryOpen(slots));
  for (const int32_t sl : slots) EXPECT_TRUE(inc.present(sl));
  EXPECT_TRUE(inc.allSupported());
}

// Opening the face F_2(1,1,2) after F_0(2,1,1) leaves the upper walls of W = (2,1,2) with the
// unheld lower edge ((2,1,2), e1) (see the L tests): refused, state unchanged -- whether W is
// carvable or not (a shell W overhangs the same way). Opening F_0(2,1,1) alone, and then the
// disjoint straight merge F_2(1,2,2) ((1,2,1)|(1,2,2); each face it holds keeps its other
// holder), is accepted. (F_1(1,2,1) instead would make another L, X, X+e0, X+e1 with notch
// (2,2,1).)
TEST(Support, OpeningThatLeavesAnUnheldLowerEdgeIsRefused) {
  for (const bool w_carvable : {true, false}) {
    const auto grid =
        w_carvable ? boxGrid(4) : boxGrid(4, Ijk::Zero(), std::vector<Ijk>{Ijk(2, 1, 2)});
    SupportState st(Structure::uniform(grid, 0.1));
    const int32_t f1 = st.slot(Face{0, Ijk(2, 1, 1)});
    const int32_t f2 = st.slot(Face{2, Ijk(1, 1, 2)});
    const int32_t f3 = st.slot(Face{2, Ijk(1, 2, 2)});
    ASSERT_GE(f1, 0);
    ASSERT_GE(f2, 0);
    ASSERT_GE(f3, 0);
    EXPECT_TRUE(st.tryOpen({f1}));
    EXPECT_FALSE(st.tryOpen({f2}));
    EXPECT_TRUE(st.present(f2));
    EXPECT_TRUE(st.tryOpen({f3}));
    EXPECT_TRUE(st.allSupported());
    Structure out = Structure::uniform(grid, 0.1);
    st.applyOpenings(&out);
    EXPECT_TRUE(isSupportFree(out));
    openFace(&out, 2, Ijk(1, 1, 2));
    EXPECT_FALSE(isSupportFree(out));
  }
}

TEST(Support, ShellFacesArePresentEvenWithZeroOffsets) {
  // A 1-cell grid with all offsets 0: its six faces border non-carvable cells, so they are
  // present, and all their edges are grounded.
  const auto grid = makeGrid({Ijk(0, 0, 0)});
  EXPECT_TRUE(isSupportFree(Structure::uniform(grid, 0.0)));
  const SupportState st(Structure::uniform(grid, 0.0));
  EXPECT_EQ(st.slot(Face{0, Ijk(0, 0, 0)}), -1);
  EXPECT_TRUE(st.allSupported());
}

// Random structures (random material, about a third of the interior faces absent): the
// incremental state's constructor and the full checker must give the same unsupported set.
// Then random open/close/undo sequences must keep agreeing.
TEST(Support, IncrementalAgreesWithFullCheckerOnRandomEdits) {
  int64_t seen_unsupported = 0, seen_boundary = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    std::mt19937 rng(seed);
    const auto grid = seed % 2 ? randomGrid(&rng, 8, 0.8) : ballGrid(&rng, 4.7, 0.1);
    Structure s = Structure::uniform(grid, 0.2);
    std::bernoulli_distribution zero(0.3);
    for (auto& o : s.off)
      for (double& x : o)
        if (zero(rng)) x = 0.0;
    SupportState st(s);
    std::vector<Face> bad;
    isSupportFree(s, &bad);
    ASSERT_EQ(st.unsupportedFaces(), bad) << "seed " << seed;
    seen_unsupported += int64_t(bad.size());

    // Presence-only view of the state: interior absent faces -> 0 offsets, present -> 0.2.
    const auto materialize = [&]() {
      Structure m = Structure::uniform(grid, 0.2);
      st.applyOpenings(&m);
      return m;
    };
    // The material of faces present in s but with one side 0 is still > 0 in `materialize`,
    // so compare presence, not offsets: rebuild once from presence.
    ASSERT_EQ(SupportState(materialize()).unsupportedFaces(), bad);

    const std::vector<int32_t> slots = interiorSlots(st);
    std::uniform_int_distribution<size_t> pick(0, slots.size() - 1);
    std::uniform_int_distribution<int> count(1, 4);
    for (int step = 0; step < 150; ++step) {
      std::vector<int32_t> edit;
      for (int n = count(rng); n > 0; --n) edit.push_back(slots[pick(rng)]);
      const bool value = (step % 3 == 0);
      st.setPresent(edit, value);
      std::vector<Face> full;
      const bool ok = isSupportFree(materialize(), &full);
      ASSERT_EQ(st.unsupportedFaces(), full) << "seed " << seed << " step " << step;
      ASSERT_EQ(st.allSupported(), ok);
      for (const Face& f : full) seen_boundary += isBoundary(*grid, f);
      if (step % 5 == 0) {  // undo and compare again, then redo
        st.undo();
        isSupportFree(materialize(), &full);
        ASSERT_EQ(st.unsupportedFaces(), full);
        st.setPresent(edit, value);
      }
    }
  }
  EXPECT_GT(seen_unsupported, 0);  // the random structures did exercise unsupported faces
  EXPECT_GT(seen_boundary, 0);     // ... including boundary faces (one carvable side)
}

// marks() / restore() return to the saved presence and support after any edits; byLevel()
// lists every tracked slot once, in increasing level, with holders one level below.
TEST(Support, MarksRestoreTheStateAndLevelsAreOrdered) {
  RandomState r(21);
  SupportState& st = r.st;
  const auto& grid = r.grid;
  st.setPresent({r.anySlot(), r.anySlot()}, false);
  const std::vector<Face> before = st.unsupportedFaces();
  const SupportState::Marks saved = st.marks();
  for (int step = 0; step < 40; ++step) st.setPresent({r.anySlot()}, step % 4 == 0);
  ASSERT_NE(st.marks().present, saved.present);  // the edits did change something
  st.restore(saved);
  EXPECT_EQ(st.unsupportedFaces(), before);
  EXPECT_EQ(st.numUnsupported(), int64_t(before.size()));
  EXPECT_EQ(st.marks().present, saved.present);
  EXPECT_EQ(st.marks().supported, saved.supported);
  // The restored state behaves like the saved one: the same edit gives the same result as on
  // a fresh state with that presence.
  const std::vector<int32_t> edit = {r.anySlot(), r.anySlot()};
  SupportState fresh(Structure::uniform(grid, 0.2));
  fresh.restore(saved);
  EXPECT_EQ(st.setPresent(edit, false), fresh.setPresent(edit, false));
  EXPECT_EQ(st.unsupportedFaces(), fresh.unsupportedFaces());

  const std::vector<int32_t>& order = st.byLevel();
  const std::vector<int32_t>& start = st.levelStarts();
  ASSERT_EQ(size_t(start.back()), order.size());
  std::vector<int> seen(6 * grid->size(), 0);
  for (size_t k = 0; k + 1 < start.size(); ++k)
    for (int32_t i = start[k]; i < start[k + 1]; ++i) {
      const int32_t sl = order[size_t(i)];
      ++seen[size_t(sl)];
      EXPECT_EQ(st.level(sl), st.level(order[0]) + int32_t(k));
      for (const int32_t h : st.holders(sl)) {
        if (h >= 0) {
          EXPECT_EQ(st.level(h), st.level(sl) - 1);
        }
      }
    }
  for (const int32_t sl : r.slots) EXPECT_EQ(seen[size_t(sl)], 1);
}

// A random grid (odd seeds) or ball (even seeds), its uniform structure's support state and
// that state's interior slots.
struct RandomSupportCase {
  explicit RandomSupportCase(unsigned seed)
      : rng(seed),
        grid(seed % 2 ? randomGrid(&rng, 8, 0.85) : ballGrid(&rng, 4.7, 0.05)),
        st(Structure::uniform(grid, 0.1)),
        slots(interiorSlots(st)),
        pick(0, slots.size() - 1) {}
  std::mt19937 rng;
  std::shared_ptr<CellGrid> grid;
  SupportState st;
  std::vector<int32_t> slots;
  std::uniform_int_distribution<size_t> pick;
};

// From a solid state, random small openings through tryOpen: an opening is kept exactly when
// the full checker says the opened structure is support-free.
TEST(Support, TryOpenAcceptsExactlyWhatTheFullCheckerAccepts) {
  int accepted = 0, refused = 0, refused_boundary = 0;
  for (const unsigned seed : {11u, 12u, 13u, 14u}) {
    RandomSupportCase rc(seed);
    std::mt19937& rng = rc.rng;
    const auto& grid = rc.grid;
    SupportState& st = rc.st;
    const std::vector<int32_t>& slots = rc.slots;
    auto& pick = rc.pick;
    for (int step = 0; step < 400; ++step) {
      // A cell and up to three of its lower/upper interior faces, like a DFS merge.
      const int32_t first = slots[pick(rng)];
      std::vector<int32_t> edit{first};
      const int32_t c = first / 3;
      for (int a = 0; a < 3; ++a)
        if (st.slot(Face{a, grid->cells[size_t(c)]}) >= 0 && (rng() & 1)) edit.push_back(3 * c + a);
      Structure trial = Structure::uniform(grid, 0.1);
      st.applyOpenings(&trial);
      for (const int32_t sl : edit) {
        const Face f = st.face(sl);
        openFace(&trial, f.axis, f.v);
      }
      std::vector<Face> bad;
      const bool expect = isSupportFree(trial, &bad);
      ASSERT_EQ(st.tryOpen(edit), expect) << "seed " << seed << " step " << step;
      (expect ? accepted : refused)++;
      // Refusals caused by a boundary face alone (a "grounded edge" rule accepted them).
      refused_boundary += !bad.empty() && std::all_of(bad.begin(), bad.end(), [&](const Face& f) {
                            return isBoundary(*grid, f);
                          });
      ASSERT_TRUE(st.allSupported());
    }
  }
  EXPECT_GT(accepted, 50);
  EXPECT_GT(refused, 50);
  EXPECT_GT(refused_boundary, 0);
}

// canOpen(slot) answers what tryOpen({slot}) does, without changing the state: on random
// support-free states reached by accepted single openings, for every interior slot.
TEST(Support, CanOpenAgreesWithTryOpen) {
  int yes = 0, no = 0;
  for (const unsigned seed : {21u, 22u, 23u}) {
    RandomSupportCase rc(seed);
    std::mt19937& rng = rc.rng;
    SupportState& st = rc.st;
    const std::vector<int32_t>& slots = rc.slots;
    auto& pick = rc.pick;
    for (int round = 0; round < 6; ++round) {
      std::vector<uint8_t> before;
      for (const int32_t sl : slots) before.push_back(st.present(sl));
      for (size_t i = 0; i < slots.size(); ++i) {
        const bool can = st.canOpen(slots[i]);
        if (i % 16 == 0) {
          std::vector<uint8_t> now;
          for (const int32_t x : slots) now.push_back(st.present(x));
          ASSERT_EQ(now, before) << "canOpen changed the state";
        }
        const bool did = st.tryOpen({slots[i]});
        ASSERT_EQ(can, did) << "seed " << seed << " round " << round << " slot " << slots[i];
        if (did) st.undo();  // back to the round's state
        ASSERT_TRUE(st.allSupported());
        (can ? yes : no)++;
      }
      // Move on: open a few random faces that can be opened.
      for (int k = 0; k < 40; ++k) st.tryOpen({slots[pick(rng)]});
    }
  }
  EXPECT_GT(yes, 100);
  EXPECT_GT(no, 100);
}

// sortFacesByLevel() gives std::sort's faceLess order, both on faces listed in (i, j, k, axis)
// order (its linear path) and on shuffled ones (its fallback).
TEST(Support, SortFacesByLevelMatchesSortByFaceLess) {
  std::mt19937 rng(21);
  std::vector<Face> lex;
  for (int i = -3; i < 4; ++i)
    for (int j = -2; j < 3; ++j)
      for (int k = 0; k < 5; ++k)
        for (int a = 0; a < 3; ++a)
          if (rng() % 3 == 0) lex.push_back(Face{a, Ijk(i, j, k)});
  ASSERT_GT(lex.size(), 50u);
  std::vector<Face> expect = lex;
  std::sort(expect.begin(), expect.end(), faceLess);
  ASSERT_NE(expect, lex);  // the two orders differ, so the test can fail
  std::vector<Face> got = lex;
  sortFacesByLevel(&got);
  EXPECT_EQ(got, expect);
  std::shuffle(lex.begin(), lex.end(), rng);
  sortFacesByLevel(&lex);
  EXPECT_EQ(lex, expect);
}

// absentFaces(): exactly the interior faces opened so far (found here from the materialised
// structure), sorted by faceLess.
TEST(Support, AbsentFacesAreTheOpenedInteriorFaces) {
  RandomState r(5);
  SupportState& st = r.st;
  const auto& grid = r.grid;
  for (int step = 0; step < 60; ++step) st.setPresent({r.anySlot()}, false);
  Structure m = Structure::uniform(grid, 0.2);
  st.applyOpenings(&m);
  std::vector<Face> expect;
  for (const Ijk& c : grid->cells)
    for (int a = 0; a < 3; ++a) {
      Ijk below = c;
      below[a] -= 1;
      if (grid->carvable(below) && m.faceMaterial(a, c) == 0.0) expect.push_back(Face{a, c});
    }
  std::sort(expect.begin(), expect.end(), faceLess);
  ASSERT_GT(expect.size(), 30u);
  EXPECT_EQ(st.absentFaces(), expect);
}

}  // namespace
}  // namespace sfcarve
