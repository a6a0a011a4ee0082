// Run-length pixel rasters: per row, the covered pixels as sorted half-open column spans.
//
// Spaces: INDEX space of a pixel grid, column x and row y (integers). How pixels map to world
// millimetres is the owner's business (see slicer.h, PixelGrid). Rows are independent; two
// pixels are 8-connected when they differ by at most one in both x and y.
//
// Invariant of a SpanRaster row: spans are sorted by x0, disjoint and not touching (a span
// ending at x1 and one starting at x1 are merged into one), so distinct spans of a row are
// never 8-connected to each other. SpanRaster::add keeps it when the spans of a row are
// added in non-decreasing x0, which every producer here does.
#pragma once
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "sfcarve/core/union_find.h"

namespace sfcarve {

// Pixel columns [x0, x1) of one row.
struct Span {
  int32_t x0, x1;
};

struct SpanRaster {
  std::vector<int32_t> start{0};  // rows + 1 offsets into spans; row r is [start[r], start[r+1])
  std::vector<Span> spans;        // all rows, row after row

  int rows() const { return int(start.size()) - 1; }
  const Span* begin(int r) const { return spans.data() + start[r]; }
  const Span* end(int r) const { return spans.data() + start[r + 1]; }
  bool rowEmpty(int r) const { return start[r] == start[r + 1]; }
  int64_t pixels() const;  // number of covered pixels, all rows

  // Writing, row after row: beginRows(), then per row add()* and endRow().
  void beginRows() {
    start.clear();
    spans.clear();
    start.push_back(0);
  }
  // Appends [x0, x1) to the row being written (the one after the last endRow), merging it
  // with the previous span of that row when they overlap or touch. Empty spans (x1 <= x0) are
  // ignored. Requires x0 >= the x0 of the previous span of the row.
  void add(int32_t x0, int32_t x1) {
    if (x1 <= x0) return;
    // (!spans.empty() is implied by the second test; it keeps GCC's -Warray-bounds quiet.)
    if (!spans.empty() && int(spans.size()) > start.back() && spans.back().x1 >= x0) {
      spans.back().x1 = std::max(spans.back().x1, x1);
      return;
    }
    spans.push_back({x0, x1});
  }
  void endRow() { start.push_back(int32_t(spans.size())); }
};

// Row operations on the spans [b, e) of one row (sorted and disjoint, as in a SpanRaster).

// The first span of [b, e) with x1 > x, or e.
const Span* firstEndingAfter(const Span* b, const Span* e, int32_t x);

// Adds a \ b of one row to the row of `out` being written.
void rowDifference(const Span* a, const Span* ae, const Span* b, const Span* be, SpanRaster* out);

// Adds a ∩ b of one row to the row of `out` being written.
void rowIntersection(const Span* a, const Span* ae, const Span* b, const Span* be, SpanRaster* out);

// Number of pixels of [x0, x1) covered by the spans [b, e).
int64_t rowOverlap(const Span* b, const Span* be, int32_t x0, int32_t x1);

// True when the spans [b, e) cover a pixel of [x0 - 1, x1 + 1), i.e. a pixel of the span
// [x0, x1) itself or one of its two horizontal neighbours. Applied to the rows y - 1, y and
// y + 1 of another raster this tests the 8-neighbourhood of a span of row y.
bool rowTouches(const Span* b, const Span* be, int32_t x0, int32_t x1);

// Unites the spans of consecutive rows that contain 8-connected pixels; the result is a
// union-find over span ids (indices into r.spans): two spans share a root exactly when they
// belong to the same 8-connected region of the raster.
UnionFind connectSpans(const SpanRaster& r);

// Pixel statistics of one region, in index space.
struct PixelRegion {
  int64_t pixels = 0;
  double sum_x = 0.0, sum_y = 0.0;  // sums of the column / row indices of the pixels
  int32_t min_x = std::numeric_limits<int32_t>::max(), min_y = min_x;  // inclusive bounds
  int32_t max_x = std::numeric_limits<int32_t>::min(), max_y = max_x;
  void addSpan(int32_t y, const Span& s) {
    const int64_t n = s.x1 - s.x0;
    pixels += n;
    sum_x += 0.5 * double(s.x0 + s.x1 - 1) * double(n);  // x0 + (x0 + 1) + ... + (x1 - 1)
    sum_y += double(y) * double(n);
    min_x = std::min(min_x, s.x0);
    max_x = std::max(max_x, s.x1 - 1);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  }
};

// The 8-connected regions of a raster, in the order of their first span in row-major order
// (lowest row, then lowest column, first).
std::vector<PixelRegion> connectedRegions(const SpanRaster& r);

}  // namespace sfcarve
