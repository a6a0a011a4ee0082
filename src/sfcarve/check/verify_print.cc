#include "sfcarve/check/verify_print.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "sfcarve/core/error.h"
#include "sfcarve/check/layer_check.h"
#include "sfcarve/check/slicer.h"
#include "sfcarve/check/verify_report.h"

namespace sfcarve {
namespace {

// A region in pixel indices -> world mm.
DefectRegion toRegion(const PixelRegion& r, const PixelGrid& g) {
  DefectRegion d;
  if (r.pixels <= 0) return d;
  const double p = g.pixel_mm;
  d.area_mm2 = double(r.pixels) * p * p;
  d.centroid_mm = {g.x0_mm + (r.sum_x / double(r.pixels) + 0.5) * p,
                   g.y0_mm + (r.sum_y / double(r.pixels) + 0.5) * p};
  d.lo_mm = {g.x0_mm + r.min_x * p, g.y0_mm + r.min_y * p};
  d.hi_mm = {g.x0_mm + (r.max_x + 1) * p, g.y0_mm + (r.max_y + 1) * p};
  return d;
}

// The defects of one kind (`member`) summed over the layers, with the `worst` layers of the
// largest area (ties: the lower layer first).
DefectStats reduce(const std::vector<LayerComparison>& layers,
                   LayerDefectCounts LayerComparison::*member, const MeshSlicer& slicer,
                   int worst) {
  const PixelGrid& g = slicer.grid();
  DefectStats st;
  std::vector<int> order;
  int64_t pixels = 0;
  for (int n = 0; n < int(layers.size()); ++n) {
    const LayerDefectCounts& a = layers[n].*member;
    if (a.regions == 0) continue;
    st.regions += a.regions;
    ++st.layers;
    pixels += a.pixels;
    order.push_back(n);
  }
  st.area_mm2 = double(pixels) * g.pixel_mm * g.pixel_mm;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return (layers[a].*member).pixels > (layers[b].*member).pixels;
  });
  if (int(order.size()) > worst) order.resize(size_t(worst));
  for (int n : order) {
    const LayerDefectCounts& a = layers[n].*member;
    LayerDefects d;
    d.layer = n;
    d.z_mm = slicer.z(n);
    d.regions = a.regions;
    d.area_mm2 = double(a.pixels) * g.pixel_mm * g.pixel_mm;
    d.largest = toRegion(a.largest, g);
    st.worst.push_back(d);
  }
  return st;
}

}  // namespace

VerifyPrint checkPrintability(const TriMesh& mesh, const std::vector<uint8_t>& outer,
                              const VerifyOptions& options, const RunContext& run) {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  mesh.bounds(&lo, &hi);
  VerifyPrint P;
  const double p = options.pixel_mm, L = options.layer_mm;
  P.z_min_mm = lo.z();
  P.z_max_mm = hi.z();
  P.overhang_limit_mm = L * std::tan(options.max_overhang_deg * M_PI / 180.0) + p;
  const double nl = std::ceil((hi.z() - lo.z()) / L - 1e-9);
  const double wx = std::ceil((hi.x() - lo.x()) / p) + 4, wy = std::ceil((hi.y() - lo.y()) / p) + 4;
  if (nl > 1e6 || wx > 2e5 || wy > 2e5)
    throwError(ErrorCode::kBadInput,
               formatText("model too large for the raster: %.0f layers, %.0f x %.0f pixels "
                          "(increase --layer or --pixel)",
                          nl, wx, wy));
  P.layers = std::max(1, int(nl));
  PixelGrid g;
  g.pixel_mm = p;
  g.x0_mm = lo.x() - 2 * p;
  g.y0_mm = lo.y() - 2 * p;
  g.width = int(wx);
  g.height = int(wy);
  P.grid_origin_mm = {g.x0_mm, g.y0_mm};
  P.grid_width = g.width;
  P.grid_height = g.height;
  const MeshSlicer slicer(mesh, outer, g, lo.z(), L, P.layers);
  const LayerComparer comparer(g.height, P.overhang_limit_mm / p);
  std::vector<LayerComparison> results(size_t(P.layers));  // layer 0 stays empty
  if (P.layers > 1) {
    // Each task slices the layer below its first one again, so tasks are independent.
    tbb::parallel_for(
        tbb::blocked_range<int>(1, P.layers, 16),
        [&](const tbb::blocked_range<int>& r) {
          SpanRaster prev, prev_env, cur, cur_env;
          SliceScratch slice_scratch;
          LayerCheckScratch check_scratch;
          slicer.slice(r.begin() - 1, &prev, &prev_env, &slice_scratch);
          for (int n = r.begin(); n != r.end(); ++n) {
            run.throwIfCancelled();
            slicer.slice(n, &cur, &cur_env, &slice_scratch);
            results[size_t(n)] = comparer.compare(prev, prev_env, cur, &check_scratch);
            std::swap(prev, cur);
            std::swap(prev_env, cur_env);
          }
        },
        tbb::simple_partitioner());
  }
  const int worst = options.worst_layers;
  P.islands_void = reduce(results, &LayerComparison::islands_void, slicer, worst);
  P.overhang_void = reduce(results, &LayerComparison::overhang_void, slicer, worst);
  P.islands_external = reduce(results, &LayerComparison::islands_external, slicer, worst);
  P.overhang_external = reduce(results, &LayerComparison::overhang_external, slicer, worst);
  return P;
}

}  // namespace sfcarve
