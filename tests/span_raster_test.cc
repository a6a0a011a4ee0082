// Tests of span rasters: row operations against per-pixel set operations on masks, and
// connected regions against a flood fill.
#include "sfcarve/check/span_raster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "test_rasters.h"

namespace sfcarve {
namespace {

using testing::Mask;
using testing::randomMask;
using testing::toMask;
using testing::toRaster;

std::vector<std::pair<int, int>> spansOf(const SpanRaster& r, int row) {
  std::vector<std::pair<int, int>> v;
  for (const Span* s = r.begin(row); s != r.end(row); ++s) v.push_back({s->x0, s->x1});
  return v;
}

using Spans = std::vector<std::pair<int, int>>;

TEST(SpanRaster, DefaultIsEmptyWithNoRows) {
  const SpanRaster r;
  EXPECT_EQ(r.rows(), 0);
  EXPECT_EQ(r.pixels(), 0);
}

TEST(SpanRaster, AddMergesOverlappingAndTouchingSpansAndIgnoresEmptyOnes) {
  SpanRaster r;
  r.beginRows();
  r.add(0, 3);
  r.add(3, 5);    // touches [0, 3)
  r.add(4, 9);    // overlaps
  r.add(7, 8);    // inside
  r.add(12, 12);  // empty
  r.add(11, 10);  // empty
  r.add(11, 13);
  r.endRow();
  r.endRow();  // an empty row
  r.add(2, 4);
  r.endRow();
  ASSERT_EQ(r.rows(), 3);
  EXPECT_EQ(spansOf(r, 0), (Spans{{0, 9}, {11, 13}}));
  EXPECT_TRUE(r.rowEmpty(1));
  EXPECT_EQ(spansOf(r, 2), (Spans{{2, 4}}));  // no merging across rows
  EXPECT_EQ(r.pixels(), 9 + 2 + 2);
}

// a = [0,10) [20,30), b = [2,4) [8,22) [25,26): worked out by hand.
TEST(SpanRaster, RowOperationsOnAHandMadeRow) {
  const Span a[] = {{0, 10}, {20, 30}};
  const Span b[] = {{2, 4}, {8, 22}, {25, 26}};
  SpanRaster d, i;
  d.beginRows();
  rowDifference(a, a + 2, b, b + 3, &d);
  d.endRow();
  EXPECT_EQ(spansOf(d, 0), (Spans{{0, 2}, {4, 8}, {22, 25}, {26, 30}}));
  i.beginRows();
  rowIntersection(a, a + 2, b, b + 3, &i);
  i.endRow();
  EXPECT_EQ(spansOf(i, 0), (Spans{{2, 4}, {8, 10}, {20, 22}, {25, 26}}));
  EXPECT_EQ(rowOverlap(b, b + 3, 3, 24), 1 + 14);
  EXPECT_EQ(rowOverlap(b, b + 3, 22, 25), 0);
  EXPECT_EQ(firstEndingAfter(b, b + 3, 3), b + 0);
  EXPECT_EQ(firstEndingAfter(b, b + 3, 4), b + 1);
  EXPECT_EQ(firstEndingAfter(b, b + 3, 26), b + 3);
}

// b covers pixels 5..7: a span touches it when it covers 4..8 or has a pixel next to them.
TEST(SpanRaster, RowTouchesIsTheHorizontalNeighbourhood) {
  const Span b[] = {{5, 8}};
  EXPECT_TRUE(rowTouches(b, b + 1, 0, 5));   // pixel 4 is next to 5
  EXPECT_FALSE(rowTouches(b, b + 1, 0, 4));  // pixel 3, then a gap at 4
  EXPECT_TRUE(rowTouches(b, b + 1, 8, 10));  // pixel 8 is next to 7
  EXPECT_FALSE(rowTouches(b, b + 1, 9, 12));
  EXPECT_TRUE(rowTouches(b, b + 1, 6, 7));
  EXPECT_FALSE(rowTouches(b, b, 0, 100));  // empty row
}

TEST(SpanRaster, RowOperationsMatchPixelSetsOnRandomRows) {
  const int w = 64;
  for (uint32_t seed = 1; seed <= 200; ++seed) {
    const Mask ma = randomMask(w, 1, 0.5, seed), mb = randomMask(w, 1, 0.4, seed + 1000);
    const SpanRaster a = toRaster(ma), b = toRaster(mb);
    SpanRaster d, i;
    d.beginRows();
    rowDifference(a.begin(0), a.end(0), b.begin(0), b.end(0), &d);
    d.endRow();
    i.beginRows();
    rowIntersection(a.begin(0), a.end(0), b.begin(0), b.end(0), &i);
    i.endRow();
    const Mask md = toMask(d, w), mi = toMask(i, w);
    for (int x = 0; x < w; ++x) {
      EXPECT_EQ(md[0][x], ma[0][x] && !mb[0][x]) << seed << " " << x;
      EXPECT_EQ(mi[0][x], ma[0][x] && mb[0][x]) << seed << " " << x;
    }
    // The outputs keep the invariant: sorted, non-touching spans (so they equal the runs).
    EXPECT_EQ(spansOf(d, 0), spansOf(toRaster(md), 0));
    EXPECT_EQ(spansOf(i, 0), spansOf(toRaster(mi), 0));
    for (int x0 = 0; x0 < w; x0 += 7)
      for (int x1 = x0 + 1; x1 <= w; x1 += 5) {
        int64_t n = 0;
        bool touch = false;
        for (int x = 0; x < w; ++x) {
          if (x >= x0 && x < x1) n += mb[0][x];
          if (x >= x0 - 1 && x <= x1) touch = touch || mb[0][x];
        }
        EXPECT_EQ(rowOverlap(b.begin(0), b.end(0), x0, x1), n);
        EXPECT_EQ(rowTouches(b.begin(0), b.end(0), x0, x1), touch);
      }
  }
}

// Diagonal neighbours are connected; a gap of one pixel separates regions.
TEST(SpanRaster, ConnectedRegionsOfAHandMadeRaster) {
  // row 0: ##..#   the two spans of row 0 are joined diagonally through row 1
  // row 1: ..##.
  // row 2: .....
  // row 3: ###.#
  const Mask m = testing::makeMask(5, 4, [](int x, int y) {
    static const char* rows[] = {"##..#", "..##.", ".....", "###.#"};
    return rows[y][x] == '#';
  });
  const std::vector<PixelRegion> g = connectedRegions(toRaster(m));
  ASSERT_EQ(g.size(), 3u);
  // In order of the first span: {(0,0),(1,0),(4,0),(2,1),(3,1)}, {(0..2,3)}, {(4,3)}.
  EXPECT_EQ(g[0].pixels, 5);
  EXPECT_DOUBLE_EQ(g[0].sum_x, 0 + 1 + 4 + 2 + 3);
  EXPECT_DOUBLE_EQ(g[0].sum_y, 0 + 0 + 0 + 1 + 1);
  EXPECT_EQ(g[0].min_x, 0);
  EXPECT_EQ(g[0].max_x, 4);
  EXPECT_EQ(g[0].min_y, 0);
  EXPECT_EQ(g[0].max_y, 1);
  EXPECT_EQ(g[1].pixels, 3);
  EXPECT_DOUBLE_EQ(g[1].sum_x, 3);
  EXPECT_DOUBLE_EQ(g[1].sum_y, 9);
  EXPECT_EQ(g[2].pixels, 1);
  EXPECT_EQ(g[2].min_x, 4);
  EXPECT_EQ(g[2].min_y, 3);
  EXPECT_TRUE(connectedRegions(SpanRaster{}).empty());
}

// Region sizes in order of first pixel (row-major), by an 8-connected flood fill.
std::vector<int64_t> floodFillSizes(const Mask& m) {
  const int h = int(m.size()), w = int(m[0].size());
  std::vector<std::vector<int>> seen(h, std::vector<int>(w, 0));
  std::vector<int64_t> sizes;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!m[y][x] || seen[y][x]) continue;
      int64_t n = 0;
      std::vector<std::pair<int, int>> stack = {{x, y}};
      seen[y][x] = 1;
      while (!stack.empty()) {
        const auto [px, py] = stack.back();
        stack.pop_back();
        ++n;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int qx = px + dx, qy = py + dy;
            if (qx < 0 || qy < 0 || qx >= w || qy >= h || !m[qy][qx] || seen[qy][qx]) continue;
            seen[qy][qx] = 1;
            stack.push_back({qx, qy});
          }
      }
      sizes.push_back(n);
    }
  return sizes;
}

TEST(SpanRaster, ConnectedRegionsMatchAFloodFill) {
  for (uint32_t seed = 1; seed <= 100; ++seed) {
    const Mask m = randomMask(30, 25, seed % 2 ? 0.35 : 0.55, seed);
    const std::vector<PixelRegion> g = connectedRegions(toRaster(m));
    std::vector<int64_t> sizes;
    for (const auto& r : g) sizes.push_back(r.pixels);
    EXPECT_EQ(sizes, floodFillSizes(m)) << seed;
  }
}

}  // namespace
}  // namespace sfcarve
