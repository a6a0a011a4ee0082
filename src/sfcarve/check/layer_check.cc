#include "sfcarve/check/layer_check.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace sfcarve {

LayerComparer::LayerComparer(int rows, double limit_px)
    : height_(rows), limit_px_(limit_px), radius_(int(std::floor(limit_px))) {}

// For each row of `below` within the limit (dy = 0, 1, -1, 2, -2, ..., +-radius), a span
// [x0, x1) of `below` covers the candidates in [x0 - w, x1 + w), w the largest integer with
// w^2 + dy^2 <= limit^2. A candidate span is done as soon as all its pixels are covered.
void LayerComparer::farPixels(const SpanRaster& cand, const SpanRaster& below,
                              SpanRaster* out) const {
  const double limit2 = limit_px_ * limit_px_;
  std::vector<uint8_t> near;
  out->beginRows();
  for (int y = 0; y < height_; ++y) {
    for (const Span* c = cand.begin(y); c != cand.end(y); ++c) {
      const int32_t a = c->x0, b = c->x1;
      near.assign(size_t(b - a), 0);
      int64_t pending = b - a;
      for (int step = 0; step <= 2 * radius_ && pending > 0; ++step) {
        const int dy = (step + 1) / 2 * ((step & 1) ? 1 : -1);
        const int r = y + dy;
        if (r < 0 || r >= height_ || below.rowEmpty(r)) continue;
        const double rest = limit2 - double(dy) * double(dy);
        if (rest < 0.0) continue;
        int32_t w = int32_t(std::floor(std::sqrt(rest)));
        while (double(w + 1) * double(w + 1) <= rest) ++w;
        while (w > 0 && double(w) * double(w) > rest) --w;
        const Span* se = below.end(r);
        for (const Span* s = firstEndingAfter(below.begin(r), se, a - w); s != se; ++s) {
          if (s->x0 - w >= b) break;
          const int32_t lo = std::max(a, s->x0 - w), hi = std::min(b, s->x1 + w);
          for (int32_t x = lo; x < hi; ++x) {
            uint8_t& n = near[size_t(x - a)];
            pending -= 1 - n;
            n = 1;
          }
        }
      }
      if (pending == 0) continue;
      int32_t run = -1;
      for (int32_t x = a; x <= b; ++x) {
        const bool far = x < b && !near[size_t(x - a)];
        if (far && run < 0) run = x;
        if (!far && run >= 0) {
          out->add(run, x);
          run = -1;
        }
      }
    }
    out->endRow();
  }
}

LayerComparison LayerComparer::compare(const SpanRaster& prev, const SpanRaster& prev_env,
                                       const SpanRaster& cur, LayerCheckScratch* sc) const {
  LayerComparison res;
  // Islands: 8-connected regions of cur touching no pixel of prev (8-neighbourhood). Per
  // region (root span id): whether it touches prev, and its pixels over prev_env.
  UnionFind uf = connectSpans(cur);
  const size_t ns = cur.spans.size();
  std::vector<uint8_t> touches(ns, 0);
  std::vector<int64_t> env_pixels(ns, 0);
  for (int y = 0; y < height_; ++y) {
    for (const Span* s = cur.begin(y); s != cur.end(y); ++s) {
      const int32_t id = uf.find(int32_t(s - cur.spans.data()));
      for (int r = std::max(0, y - 1); r <= std::min(height_ - 1, y + 1); ++r)
        if (!touches[id] && rowTouches(prev.begin(r), prev.end(r), s->x0, s->x1)) touches[id] = 1;
      env_pixels[id] += rowOverlap(prev_env.begin(y), prev_env.end(y), s->x0, s->x1);
    }
  }
  std::vector<int32_t> slot(ns, -1);
  std::vector<PixelRegion> islands;
  std::vector<uint8_t> island_void;
  SpanRaster& kept = sc->kept;  // cur without its island spans
  kept.beginRows();
  for (int y = 0; y < height_; ++y) {
    for (const Span* s = cur.begin(y); s != cur.end(y); ++s) {
      const int32_t id = uf.find(int32_t(s - cur.spans.data()));
      if (touches[id]) {
        kept.add(s->x0, s->x1);
        continue;
      }
      if (slot[id] < 0) {
        slot[id] = int32_t(islands.size());
        islands.emplace_back();
        island_void.push_back(env_pixels[id] > 0);
      }
      islands[slot[id]].addSpan(y, *s);
    }
    kept.endRow();
  }
  for (size_t i = 0; i < islands.size(); ++i)
    (island_void[i] ? res.islands_void : res.islands_external).add(islands[i]);

  // Overhang: new material (kept, not in prev), split by the envelope below.
  SpanRaster &cand_void = sc->cand_void, &cand_ext = sc->cand_ext, &tmp = sc->tmp;
  cand_void.beginRows();
  cand_ext.beginRows();
  for (int y = 0; y < height_; ++y) {
    tmp.beginRows();
    rowDifference(kept.begin(y), kept.end(y), prev.begin(y), prev.end(y), &tmp);
    tmp.endRow();
    rowIntersection(tmp.begin(0), tmp.end(0), prev_env.begin(y), prev_env.end(y), &cand_void);
    rowDifference(tmp.begin(0), tmp.end(0), prev_env.begin(y), prev_env.end(y), &cand_ext);
    cand_void.endRow();
    cand_ext.endRow();
  }
  SpanRaster& far = sc->far;
  if (!cand_void.spans.empty()) {
    farPixels(cand_void, prev, &far);
    for (const PixelRegion& g : connectedRegions(far)) res.overhang_void.add(g);
  }
  if (!cand_ext.spans.empty()) {
    farPixels(cand_ext, prev, &far);
    for (const PixelRegion& g : connectedRegions(far)) res.overhang_external.add(g);
  }
  return res;
}

}  // namespace sfcarve
