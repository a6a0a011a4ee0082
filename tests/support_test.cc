// Tests of the exact support rule (METHOD.md section 6): the full checker isSupportFree() and
// the incremental SupportState. Expected results of the hand-built cases are derived from the
// rule in the comments, not from the code.
#include "sfcarve/support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <vector>

namespace sfcarve {
namespace {

std::shared_ptr<CellGrid> makeGrid(std::vector<Ijk> cells) {
  auto g = std::make_shared<CellGrid>();
  g->geom = LatticeGeometry::make(1.0, 30.0);
  g->cells = std::move(cells);
  g->rebuildLookup();
  return g;
}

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
// so that box_lo != 0 is exercised.
std::shared_ptr<CellGrid> randomGrid(std::mt19937* rng, int n, double p) {
  std::bernoulli_distribution keep(p);
  std::vector<Ijk> cells;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        if (keep(*rng)) cells.push_back(Ijk(i - 3, j + 2, k - 1));
  return makeGrid(cells);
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

TEST(Support, SolidUniformAndEmptyStructuresAreSupportFree) {
  std::mt19937 rng(7);
  for (const auto& grid : {boxGrid(5), randomGrid(&rng, 9, 0.7), randomGrid(&rng, 7, 0.95)}) {
    for (const double tau : {0.5, 0.2, 0.01, 0.0}) {
      const Structure s = Structure::uniform(grid, tau);
      std::vector<Face> bad{Face{}};
      EXPECT_TRUE(isSupportFree(s, &bad)) << "tau " << tau;
      EXPECT_TRUE(bad.empty());
      const SupportState st(s);
      EXPECT_TRUE(st.allSupported()) << "tau " << tau;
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

// Same L, but W is not carvable (shell): E is grounded, the walls of W are shell faces.
TEST(Support, LShapedNotchNextToShellIsGrounded) {
  const auto grid = boxGrid(4, Ijk::Zero(), {Ijk(2, 1, 2)});
  Structure s = Structure::uniform(grid, 0.2);
  openFace(&s, 0, Ijk(2, 1, 1));
  openFace(&s, 2, Ijk(1, 1, 2));
  EXPECT_TRUE(isSupportFree(s));
  EXPECT_TRUE(SupportState(s).allSupported());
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
// ungrounded lower edge ((2,1,2), e1) (see the L test): refused, state unchanged. With W
// outside the grid the edge is grounded and the same opening is accepted.
TEST(Support, OpeningThatLeavesAnUngroundedLowerEdgeIsRefused) {
  for (const bool w_carvable : {true, false}) {
    const auto grid =
        w_carvable ? boxGrid(4) : boxGrid(4, Ijk::Zero(), std::vector<Ijk>{Ijk(2, 1, 2)});
    SupportState st(Structure::uniform(grid, 0.1));
    const int32_t f1 = st.slot(Face{0, Ijk(2, 1, 1)});
    const int32_t f2 = st.slot(Face{2, Ijk(1, 1, 2)});
    ASSERT_GE(f1, 0);
    ASSERT_GE(f2, 0);
    EXPECT_TRUE(st.tryOpen({f1}));
    EXPECT_EQ(st.tryOpen({f2}), !w_carvable);
    EXPECT_EQ(st.present(f2), w_carvable);
    EXPECT_TRUE(st.allSupported());
    Structure out = Structure::uniform(grid, 0.1);
    st.applyOpenings(&out);
    EXPECT_TRUE(isSupportFree(out));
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
  int64_t seen_unsupported = 0;
  for (const unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    std::mt19937 rng(seed);
    const auto grid = randomGrid(&rng, 8, 0.8);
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
      if (step % 5 == 0) {  // undo and compare again, then redo
        st.undo();
        isSupportFree(materialize(), &full);
        ASSERT_EQ(st.unsupportedFaces(), full);
        st.setPresent(edit, value);
      }
    }
  }
  EXPECT_GT(seen_unsupported, 0);  // the random structures did exercise unsupported faces
}

// From a solid state, random small openings through tryOpen: an opening is kept exactly when
// the full checker says the opened structure is support-free.
TEST(Support, TryOpenAcceptsExactlyWhatTheFullCheckerAccepts) {
  int accepted = 0, refused = 0;
  for (const unsigned seed : {11u, 12u, 13u}) {
    std::mt19937 rng(seed);
    const auto grid = randomGrid(&rng, 8, 0.85);
    SupportState st(Structure::uniform(grid, 0.1));
    const std::vector<int32_t> slots = interiorSlots(st);
    std::uniform_int_distribution<size_t> pick(0, slots.size() - 1);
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
      const bool expect = isSupportFree(trial);
      ASSERT_EQ(st.tryOpen(edit), expect) << "seed " << seed << " step " << step;
      (expect ? accepted : refused)++;
      ASSERT_TRUE(st.allSupported());
    }
  }
  EXPECT_GT(accepted, 50);
  EXPECT_GT(refused, 50);
}

}  // namespace
}  // namespace sfcarve
