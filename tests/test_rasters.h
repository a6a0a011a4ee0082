// Span rasters from pixel masks and back, for tests (index space, row-major masks).
#pragma once
#include <cstdint>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "sfcarve/check/span_raster.h"

namespace sfcarve::testing {

// A width x height mask, mask[y][x] != 0 for covered pixels.
using Mask = std::vector<std::vector<uint8_t>>;

inline Mask makeMask(int width, int height, const std::function<bool(int, int)>& covered) {
  Mask m(size_t(height), std::vector<uint8_t>(size_t(width), 0));
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) m[y][x] = covered(x, y) ? 1 : 0;
  return m;
}

inline Mask randomMask(int width, int height, double density, uint32_t seed) {
  std::mt19937 rng(seed);
  std::bernoulli_distribution on(density);
  return makeMask(width, height, [&](int, int) { return on(rng); });
}

// One span per maximal run of covered pixels, written directly (not through SpanRaster::add).
inline SpanRaster toRaster(const Mask& m) {
  SpanRaster r;
  r.start = {0};
  r.spans.clear();
  for (const auto& row : m) {
    const int w = int(row.size());
    for (int x = 0; x < w;) {
      if (!row[x]) {
        ++x;
        continue;
      }
      int e = x;
      while (e < w && row[e]) ++e;
      r.spans.push_back({x, e});
      x = e;
    }
    r.start.push_back(int32_t(r.spans.size()));
  }
  return r;
}

inline Mask toMask(const SpanRaster& r, int width) {
  Mask m(size_t(r.rows()), std::vector<uint8_t>(size_t(width), 0));
  for (int y = 0; y < r.rows(); ++y)
    for (const Span* s = r.begin(y); s != r.end(y); ++s)
      for (int x = s->x0; x < s->x1; ++x) m[y][x] = 1;
  return m;
}

inline int64_t count(const Mask& m) {
  int64_t n = 0;
  for (const auto& row : m)
    for (uint8_t v : row) n += v;
  return n;
}

}  // namespace sfcarve::testing
