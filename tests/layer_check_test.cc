// Tests of the layer-over-layer check on hand-made pixel masks whose islands and overhang are
// worked out by hand, and of farPixels against a brute-force distance test.
#include "sfcarve/check/layer_check.h"

#include <gtest/gtest.h>

#include <cstdint>

#include "test_rasters.h"

namespace sfcarve {
namespace {

using testing::makeMask;
using testing::Mask;
using testing::randomMask;
using testing::toMask;
using testing::toRaster;

const int kSize = 20;

SpanRaster square(int x0, int x1, int y0, int y1) {
  return toRaster(
      makeMask(kSize, kSize, [&](int x, int y) { return x >= x0 && x < x1 && y >= y0 && y < y1; }));
}

// [0, 20)^2 without the hole [h0, h1)^2.
SpanRaster ring(int h0, int h1) {
  return toRaster(makeMask(
      kSize, kSize, [&](int x, int y) { return !(x >= h0 && x < h1 && y >= h0 && y < h1); }));
}

LayerComparison compare(const SpanRaster& prev, const SpanRaster& prev_env, const SpanRaster& cur,
                        double limit_px) {
  LayerCheckScratch sc;
  return LayerComparer(kSize, limit_px).compare(prev, prev_env, cur, &sc);
}

void expectNone(const LayerDefectCounts& c) {
  EXPECT_EQ(c.regions, 0u);
  EXPECT_EQ(c.pixels, 0);
}

// Pixels within a distance of 2.5 of one pixel: the 5 x 5 block without its 4 corners (8 >
// 6.25); within exactly 2: the 13 pixels with dx^2 + dy^2 <= 4 (the limit is inclusive).
TEST(LayerComparer, FarPixelsAroundOnePixel) {
  const SpanRaster all = square(0, kSize, 0, kSize), one = square(10, 11, 10, 11);
  SpanRaster far;
  LayerComparer(kSize, 2.5).farPixels(all, one, &far);
  EXPECT_EQ(far.pixels(), kSize * kSize - 21);
  const Mask m = toMask(far, kSize);
  EXPECT_EQ(m[10][10], 0);
  EXPECT_EQ(m[11][12], 0);  // dx 2, dy 1
  EXPECT_EQ(m[12][12], 1);  // dx 2, dy 2
  EXPECT_EQ(m[10][13], 1);
  LayerComparer(kSize, 2.0).farPixels(all, one, &far);
  EXPECT_EQ(far.pixels(), kSize * kSize - 13);
  LayerComparer(kSize, 0.0).farPixels(all, one, &far);
  EXPECT_EQ(far.pixels(), kSize * kSize - 1);
  LayerComparer(kSize, 2.5).farPixels(all, square(0, 0, 0, 0), &far);
  EXPECT_EQ(far.pixels(), kSize * kSize);  // nothing below: everything is far
}

TEST(LayerComparer, FarPixelsMatchBruteForce) {
  for (uint32_t seed = 1; seed <= 40; ++seed) {
    const Mask cand = randomMask(kSize, kSize, 0.5, seed);
    const Mask below = randomMask(kSize, kSize, 0.03, seed + 500);
    const double limit = 0.7 * (seed % 7);
    SpanRaster far;
    LayerComparer(kSize, limit).farPixels(toRaster(cand), toRaster(below), &far);
    const Mask got = toMask(far, kSize);
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        bool near = false;
        for (int v = 0; v < kSize; ++v)
          for (int u = 0; u < kSize; ++u)
            if (below[v][u] && (u - x) * (u - x) + (v - y) * (v - y) <= limit * limit) near = true;
        EXPECT_EQ(got[y][x] != 0, cand[y][x] && !near) << seed << " " << x << " " << y;
      }
  }
}

TEST(LayerComparer, SameLayerAgainHasNoDefects) {
  const SpanRaster s = square(3, 12, 4, 9);
  const LayerComparison r = compare(s, s, s, 1.5);
  expectNone(r.islands_void);
  expectNone(r.islands_external);
  expectNone(r.overhang_void);
  expectNone(r.overhang_external);
}

// A 2 x 2 blob in the middle of a void (the hole [5, 15)^2 of the ring below, inside the
// envelope) is a void island; the ring itself continues.
TEST(LayerComparer, BlobOverAVoidIsAVoidIsland) {
  const SpanRaster prev = ring(5, 15), env = square(0, kSize, 0, kSize);
  const SpanRaster cur = toRaster(makeMask(kSize, kSize, [](int x, int y) {
    const bool hole = x >= 5 && x < 15 && y >= 5 && y < 15;
    return !hole || (x >= 9 && x < 11 && y >= 9 && y < 11);
  }));
  const LayerComparison r = compare(prev, env, cur, 1.5);
  EXPECT_EQ(r.islands_void.regions, 1u);
  EXPECT_EQ(r.islands_void.pixels, 4);
  EXPECT_DOUBLE_EQ(r.islands_void.largest.sum_x, 9 + 10 + 9 + 10);
  EXPECT_EQ(r.islands_void.largest.min_y, 9);
  EXPECT_EQ(r.islands_void.largest.max_x, 10);
  expectNone(r.islands_external);
  expectNone(r.overhang_void);  // the island is not counted again as overhang
  expectNone(r.overhang_external);
}

// Outside the envelope below the same blob is an external island; a pixel diagonally next to
// the material below is no island, but overhang when the limit is below its distance sqrt 2.
TEST(LayerComparer, ExternalIslandAndDiagonalContact) {
  const SpanRaster prev = square(0, 5, 0, 5);
  const SpanRaster cur = toRaster(makeMask(kSize, kSize, [](int x, int y) {
    return (x < 5 && y < 5) || (x >= 10 && x < 12 && y < 2) || (x == 5 && y == 5);
  }));
  const LayerComparison tight = compare(prev, prev, cur, 1.0);
  EXPECT_EQ(tight.islands_external.regions, 1u);
  EXPECT_EQ(tight.islands_external.pixels, 4);
  expectNone(tight.islands_void);
  EXPECT_EQ(tight.overhang_external.regions, 1u);
  EXPECT_EQ(tight.overhang_external.pixels, 1);
  EXPECT_EQ(tight.overhang_external.largest.min_x, 5);
  EXPECT_EQ(tight.overhang_external.largest.min_y, 5);
  expectNone(tight.overhang_void);
  const LayerComparison loose = compare(prev, prev, cur, 1.5);
  EXPECT_EQ(loose.islands_external.regions, 1u);
  expectNone(loose.overhang_external);
}

// Contact through a corner counts: one pixel diagonally above-right of the pixel below is
// supported (no island; overhang only for a limit below sqrt 2), one two pixels away is not.
TEST(LayerComparer, CornerContactWithTheRowBelowOrAbove) {
  const SpanRaster prev = square(10, 11, 10, 11);
  for (int d : {1, -1}) {
    const SpanRaster corner = square(10 + d, 11 + d, 10 + d, 11 + d);
    const LayerComparison r = compare(prev, prev, corner, 1.0);
    expectNone(r.islands_external);
    EXPECT_EQ(r.overhang_external.pixels, 1) << d;
    expectNone(compare(prev, prev, corner, 1.5).overhang_external);
    const SpanRaster apart = square(10 + 2 * d, 11 + 2 * d, 10 + d, 11 + d);
    EXPECT_EQ(compare(prev, prev, apart, 5.0).islands_external.pixels, 1) << d;
  }
}

// A ledge growing 3 pixels into the void from every wall of the hole [5, 15)^2 below. The
// distance of hole pixel (x, y) to the ring is min(x - 4, 15 - x, y - 4, 15 - y); with the
// limit 1.5 the pixels at distance >= 2 overhang: [6, 14)^2 without the still open [8, 12)^2,
// 64 - 16 = 48 pixels in one 8-connected band. With the limit 3.5 nothing overhangs.
TEST(LayerComparer, LedgeIntoAVoidOverhangsBeyondTheLimit) {
  const SpanRaster prev = ring(5, 15), env = square(0, kSize, 0, kSize), cur = ring(8, 12);
  const LayerComparison r = compare(prev, env, cur, 1.5);
  EXPECT_EQ(r.overhang_void.regions, 1u);
  EXPECT_EQ(r.overhang_void.pixels, 48);
  EXPECT_EQ(r.overhang_void.largest.min_x, 6);
  EXPECT_EQ(r.overhang_void.largest.max_x, 13);
  expectNone(r.overhang_external);
  expectNone(r.islands_void);
  expectNone(r.islands_external);
  expectNone(compare(prev, env, cur, 3.5).overhang_void);
}

// Two separate overhangs in one layer: both counted, the larger one reported as largest.
TEST(LayerComparer, LargestOfTwoOverhangs) {
  const SpanRaster prev = square(5, 15, 5, 15);
  const SpanRaster cur = toRaster(makeMask(kSize, kSize, [](int x, int y) {
    return (x >= 5 && x < 15 && y >= 5 && y < 15) || (x >= 15 && x < 19 && y >= 6 && y < 8) ||
           (x >= 7 && x < 9 && y >= 0 && y < 5);
  }));
  // Limit 1: new pixels at x = 15 (or y = 4) are next to the square; the rest overhang:
  // x = 16..18, y = 6..7 (6 pixels) and x = 7..8, y = 0..3 (8 pixels).
  const LayerComparison r = compare(prev, prev, cur, 1.0);
  EXPECT_EQ(r.overhang_external.regions, 2u);
  EXPECT_EQ(r.overhang_external.pixels, 14);
  EXPECT_EQ(r.overhang_external.largest.pixels, 8);
  EXPECT_EQ(r.overhang_external.largest.min_x, 7);
}

}  // namespace
}  // namespace sfcarve
