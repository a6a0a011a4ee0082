#include "sfcarve/check/span_raster.h"

#include <algorithm>

namespace sfcarve {

int64_t SpanRaster::pixels() const {
  int64_t n = 0;
  for (const Span& s : spans) n += s.x1 - s.x0;
  return n;
}

const Span* firstEndingAfter(const Span* b, const Span* e, int32_t x) {
  return std::upper_bound(b, e, x, [](int32_t v, const Span& s) { return v < s.x1; });
}

void rowDifference(const Span* a, const Span* ae, const Span* b, const Span* be, SpanRaster* out) {
  for (; a != ae; ++a) {
    int32_t x = a->x0;
    const Span* k = firstEndingAfter(b, be, x);
    for (; k != be && k->x0 < a->x1; ++k) {
      if (k->x0 > x) out->add(x, k->x0);
      x = std::max(x, k->x1);
      if (x >= a->x1) break;
    }
    if (x < a->x1) out->add(x, a->x1);
  }
}

void rowIntersection(const Span* a, const Span* ae, const Span* b, const Span* be,
                     SpanRaster* out) {
  while (a != ae && b != be) {
    const int32_t lo = std::max(a->x0, b->x0), hi = std::min(a->x1, b->x1);
    if (lo < hi) out->add(lo, hi);
    if (a->x1 < b->x1)
      ++a;
    else
      ++b;
  }
}

int64_t rowOverlap(const Span* b, const Span* be, int32_t x0, int32_t x1) {
  int64_t n = 0;
  for (const Span* k = firstEndingAfter(b, be, x0); k != be && k->x0 < x1; ++k)
    n += std::min(k->x1, x1) - std::max(k->x0, x0);
  return n;
}

bool rowTouches(const Span* b, const Span* be, int32_t x0, int32_t x1) {
  const Span* k = firstEndingAfter(b, be, x0 - 1);
  return k != be && k->x0 < x1 + 1;
}

UnionFind connectSpans(const SpanRaster& r) {
  UnionFind uf(r.spans.size());
  for (int y = 0; y + 1 < r.rows(); ++y) {
    // Merge walk over rows y and y + 1: spans a and b are 8-connected when
    // [a.x0 - 1, a.x1] meets [b.x0, b.x1 - 1].
    const Span *a = r.begin(y), *ae = r.end(y), *b = r.begin(y + 1), *be = r.end(y + 1);
    while (a != ae && b != be) {
      if (a->x0 <= b->x1 && b->x0 <= a->x1)
        uf.unite(int32_t(a - r.spans.data()), int32_t(b - r.spans.data()));
      if (a->x1 < b->x1)
        ++a;
      else
        ++b;
    }
  }
  return uf;
}

std::vector<PixelRegion> connectedRegions(const SpanRaster& r) {
  std::vector<PixelRegion> regions;
  if (r.spans.empty()) return regions;
  UnionFind uf = connectSpans(r);
  std::vector<int32_t> slot(r.spans.size(), -1);  // root span id -> index into regions
  for (int y = 0; y < r.rows(); ++y) {
    for (const Span* s = r.begin(y); s != r.end(y); ++s) {
      const int32_t root = uf.find(int32_t(s - r.spans.data()));
      if (slot[root] < 0) {
        slot[root] = int32_t(regions.size());
        regions.emplace_back();
      }
      regions[slot[root]].addSpan(y, *s);
    }
  }
  return regions;
}

}  // namespace sfcarve
