// Printability of one layer given the layer below it: islands and overhang, in pixels.
//
// Inputs are rasters on one pixel grid (span_raster.h), all with the same number of rows, in
// INDEX space; distances are in pixels (between pixel centres). For layer n and the layer
// n - 1 below it:
//   material  (cur, prev): what is printed in the layer;
//   envelope  (prev_env):  the inside of the outer shells in the layer below, voids
//                          included, so that prev_env \ prev is the void (or inner hole)
//                          directly below.
// Defects of the layer, each split by whether it lies over the envelope below ("void") or
// outside it ("external"):
//   island:   an 8-connected region of cur none of whose pixels is in, or 8-adjacent to, a
//             pixel of prev. A void island has at least one pixel over prev_env.
//   overhang: the pixels of cur that are not in an island, not in prev, and farther than
//             limit_px from every pixel of prev (exact Euclidean distance); void overhang is
//             the part over prev_env. Counted as 8-connected regions.
#pragma once
#include <cstddef>
#include <cstdint>

#include "sfcarve/check/span_raster.h"

namespace sfcarve {

// The defects of one kind in one layer.
struct LayerDefectCounts {
  size_t regions = 0;   // 8-connected regions
  int64_t pixels = 0;   // pixels of all regions
  PixelRegion largest;  // the region with the most pixels (the first of equals)
  void add(const PixelRegion& r) {
    ++regions;
    pixels += r.pixels;
    if (r.pixels > largest.pixels) largest = r;
  }
};

struct LayerComparison {
  LayerDefectCounts islands_void, islands_external, overhang_void, overhang_external;
};

// Buffers reused from layer to layer by one thread (capacity only, no state between calls).
struct LayerCheckScratch {
  SpanRaster kept, cand_void, cand_ext, tmp, far;
};

class LayerComparer {
 public:
  // rows: the number of rows of every raster passed in; limit_px >= 0: the overhang limit.
  LayerComparer(int rows, double limit_px);

  // Writes to `out` (same rows) the pixels of `cand` farther than limit_px from every pixel
  // of `below`.
  void farPixels(const SpanRaster& cand, const SpanRaster& below, SpanRaster* out) const;

  // The islands and overhang of layer `cur` over `prev` / `prev_env` (see the top of file).
  LayerComparison compare(const SpanRaster& prev, const SpanRaster& prev_env, const SpanRaster& cur,
                          LayerCheckScratch* scratch) const;

 private:
  int height_;
  double limit_px_;
  int radius_;  // floor(limit_px): the farthest row of `below` that can be within the limit
};

}  // namespace sfcarve
