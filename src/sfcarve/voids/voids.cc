// Voids to mesh: cavities, colouring, the viewing grid and the parallel meshing of the colours
// (one colour: voids_mesh.cc); snapping of small voids.
#include "sfcarve/voids/voids.h"

#include <openvdb/tools/Prune.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/geometry/mesh_cleanup.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/core/union_find.h"
#include "sfcarve/voids/detail/colour_mesh.h"
#include "sfcarve/voids/void_sdf.h"

namespace sfcarve {
namespace {

// Cavities: hollow cells united through open faces whose cross-sections overlap with positive
// area. Returns the cells of every cavity (ascending ids; cavities in order of their lowest
// cell id) and sets (*cavity)[id] (-1 when not hollow).
std::vector<std::vector<int32_t>> findCavities(const Structure& s, const VoidContext& ctx,
                                               std::vector<int32_t>* cavity) {
  const CellGrid& grid = *s.grid;
  const size_t nc = grid.size();
  UnionFind uf(nc);
  for (size_t id = 0; id < nc; ++id) {
    if (!ctx.hollow[id]) continue;
    for (int a = 0; a < 3; ++a) {
      Ijk m = grid.cells[id];
      m[a] += 1;
      const int32_t nb = grid.find(m);
      if (nb < 0 || !ctx.hollow[nb]) continue;
      if (s.off[id][2 * a + 1] != 0.0 || s.off[nb][2 * a] != 0.0) continue;
      bool overlap = true;
      for (int b = 0; b < 3; ++b) {
        if (b == a) continue;
        const double lo = std::max(ctx.box[id].lo[b], ctx.box[nb].lo[b]);
        const double hi = std::min(ctx.box[id].hi[b], ctx.box[nb].hi[b]);
        if (!(hi > lo)) overlap = false;
      }
      if (overlap) uf.unite(int32_t(id), nb);
    }
  }
  cavity->assign(nc, -1);
  std::vector<int32_t> rootCavity(nc, -1);
  std::vector<std::vector<int32_t>> cells;
  for (size_t id = 0; id < nc; ++id) {
    if (!ctx.hollow[id]) continue;
    const int32_t r = uf.find(int32_t(id));
    if (rootCavity[r] < 0) {
      rootCavity[r] = int32_t(cells.size());
      cells.emplace_back();
    }
    (*cavity)[id] = rootCavity[r];
    cells[(*cavity)[id]].push_back(int32_t(id));
  }
  return cells;
}

// Greedy colouring in cavity order: each cavity takes the lowest colour not used by a cavity
// with a cell in the 26-neighbourhood of one of its cells. Sets ctx->colour; returns the
// number of colours.
int colourCavities(const std::vector<int32_t>& cavity,
                   const std::vector<std::vector<int32_t>>& cavityCells, VoidContext* ctx) {
  const CellGrid& grid = *ctx->grid;
  std::vector<int32_t> cavColour(cavityCells.size(), -1);
  std::vector<uint8_t> used;
  int ncol = 0;
  for (size_t cv = 0; cv < cavityCells.size(); ++cv) {
    used.assign(size_t(ncol) + 1, 0);
    for (int32_t id : cavityCells[cv]) {
      const Ijk& c = grid.cells[id];
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int32_t nb = grid.find(c + Ijk(dx, dy, dz));
            if (nb < 0 || cavity[nb] < 0 || cavity[nb] == int32_t(cv)) continue;
            const int32_t col = cavColour[cavity[nb]];
            if (col >= 0) used[col] = 1;
          }
    }
    int col = 0;
    while (used[col]) ++col;
    cavColour[cv] = col;
    ncol = std::max(ncol, col + 1);
  }
  for (size_t id = 0; id < grid.size(); ++id) {
    if (ctx->hollow[id]) ctx->colour[id] = cavColour[cavity[id]];
  }
  return ncol;
}

// Samples per cell edge for each colour (VoidMeshOptions::min_samples_per_cell): the fewest of
// M, 2M, ... below N at which every box of the colour is kLocalBoxSamples wide and both sides
// of every wall between two of its boxes are kLocalWallSideSamples thick; else N.
std::vector<int> colourSamples(const Structure& s, const VoidContext& ctx, int ncol,
                               const VoidMeshOptions& o) {
  const int n = o.samples_per_cell;
  std::vector<int> out(size_t(std::max(ncol, 0)), n);
  if (o.min_samples_per_cell <= 0 || o.min_samples_per_cell >= n) return out;
  const CellGrid& grid = *ctx.grid;
  std::vector<double> width(out.size(), 1.0), side(out.size(), 1.0);  // lattice units
  for (size_t id = 0; id < grid.size(); ++id) {
    if (!ctx.hollow[id]) continue;
    const size_t col = size_t(ctx.colour[id]);
    const FaceOffsets& f = s.off[id];
    for (int a = 0; a < 3; ++a) {
      width[col] = std::min(width[col], 1.0 - f[2 * a] - f[2 * a + 1]);
      Ijk m = grid.cells[id];
      m[a] += 1;
      const int32_t nb = grid.find(m);
      if (nb < 0 || !ctx.hollow[nb] || ctx.colour[nb] != ctx.colour[id]) continue;
      const double lo = f[2 * a + 1], hi = s.off[nb][2 * a];
      if (lo == 0.0 && hi == 0.0) continue;  // an opened face: no wall
      side[col] = std::min({side[col], lo, hi});
    }
  }
  for (size_t c = 0; c < out.size(); ++c) {
    for (int m = o.min_samples_per_cell; m < n; m *= 2) {
      if (width[c] * m >= kLocalBoxSamples && side[c] * m >= kLocalWallSideSamples) {
        out[c] = m;
        break;
      }
    }
  }
  return out;
}

// Makes the all-voids SDF `g` the viewing grid: its name, transform and the metadata that says
// what it holds.
void finishViewingGrid(const VoidContext& ctx, const LatticeGeometry& geom,
                       const openvdb::FloatGrid::Ptr& g) {
  g->setName("voids");
  g->setTransform(shearedTransform(geom, ctx.n));
  g->setGridClass(openvdb::GRID_UNKNOWN);
  g->insertMeta("value", openvdb::StringMetadata(
      "signed distance to the union of the carved void boxes, in samples; negative inside the "
      "voids; +-background (sfcarve_band_samples) beyond the narrow band"));
  g->insertMeta("sfcarve_sdf_units", openvdb::StringMetadata(
      "samples (index units): 1 sample = 1/N lattice units along each lattice axis, "
      "N = sfcarve_samples_per_cell samples per cell edge; not mm, not isotropic"));
  g->insertMeta("index_to_world", openvdb::StringMetadata(
      "p = origin + A (v + 1/2) / N for grid index v; origin = lattice_origin_mm, A = columns "
      "lattice_a1_mm, lattice_a2_mm, lattice_a3_mm (a sheared map)"));
  g->insertMeta("grid_class_note", openvdb::StringMetadata(
      "class unknown on purpose: distances in samples on a sheared map are not world "
      "distances, so this is not an OpenVDB level set"));
  g->insertMeta("sfcarve_samples_per_cell", openvdb::Int32Metadata(ctx.n));
  g->insertMeta("sfcarve_band_samples", openvdb::DoubleMetadata(ctx.band));
  auto vec = [](const Eigen::Vector3d& v) { return openvdb::Vec3d(v.x(), v.y(), v.z()); };
  g->insertMeta("lattice_origin_mm", openvdb::Vec3DMetadata(vec(geom.origin)));
  for (int k = 0; k < 3; ++k) {
    g->insertMeta("lattice_a" + std::to_string(k + 1) + "_mm",
                  openvdb::Vec3DMetadata(vec(geom.A.col(k))));
  }
}

}  // namespace

bool VoidMeshOptions::IsValid(std::string* error) const {
  std::ostringstream e;
  if (samples_per_cell < 2 || samples_per_cell > 32) {
    e << "VoidMeshOptions::samples_per_cell must be in [2, 32], got " << samples_per_cell;
  } else if (!(band_samples >= 2.0 && band_samples <= 8.0)) {
    e << "band_samples must be in [2, 8], got " << band_samples;
  } else if (!(adaptivity >= 0.0 && adaptivity <= 1.0)) {
    e << "VoidMeshOptions::adaptivity must be in [0, 1], got " << adaptivity;
  } else if (!(max_deviation_samples > 0.0 && max_deviation_samples <= 2.0)) {
    e << "max_deviation_samples must be in (0, 2], got " << max_deviation_samples;
  } else if (min_samples_per_cell != 0 &&
             (min_samples_per_cell < 2 || min_samples_per_cell > 32)) {
    e << "min_samples_per_cell must be 0 or in [2, 32], got " << min_samples_per_cell;
  }
  if (e.tellp() > 0) {
    if (error) *error = e.str();
    return false;
  }
  return true;
}

openvdb::math::Transform::Ptr shearedTransform(const LatticeGeometry& geom,
                                               int samples_per_cell) {
  // OpenVDB uses row vectors: world = [index, 1] * M, so M's 3x3 block is (A / N)^T and the
  // translation row is the world point of grid index 0, lattice u = kSampleShift / N (1, 1, 1).
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  const Eigen::Vector3d o0 =
      geom.toWorld(Eigen::Vector3d::Constant(kSampleShift / samples_per_cell));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = geom.A(c, r) / samples_per_cell;
    m(3, r) = o0(r);
  }
  return openvdb::math::Transform::createLinearTransform(m);
}

VoidMeshResult meshVoids(const Structure& s, const VoidMeshOptions& options,
                         const RunContext& run) {
  std::string err;
  if (!options.IsValid(&err)) throwError(ErrorCode::kBadOptions, "voids: " + err);
  if (!s.grid) throwError(ErrorCode::kBadInput, "voids: structure has no cell grid");
  const CellGrid& grid = *s.grid;
  if (s.off.size() != grid.size()) {
    throwError(ErrorCode::kBadInput, "voids: structure has " + std::to_string(s.off.size()) +
                                         " offsets for " + std::to_string(grid.size()) +
                                         " cells");
  }
  for (size_t id = 0; id < s.off.size(); ++id) {
    for (double o : s.off[id]) {
      if (!(o >= 0.0 && o <= 1.0)) {
        throwError(ErrorCode::kBadInput,
                   "voids: cell " + std::to_string(id) + " has a face offset outside [0, 1]");
      }
    }
  }
  openvdb::initialize();

  VoidMeshResult res;
  const VoidClock::time_point t0 = VoidClock::now();
  VoidContext ctx = makeVoidContext(s, options.samples_per_cell, options.band_samples);
  for (uint8_t h : ctx.hollow) res.carved_cells += h;
  res.predicted = voidBoxMoments(s);
  std::vector<int32_t> cavity;
  const std::vector<std::vector<int32_t>> cavityCells = findCavities(s, ctx, &cavity);
  res.cavities = cavityCells.size();
  const int ncol = colourCavities(cavity, cavityCells, &ctx);
  res.colours = size_t(ncol);
  // Local sample density: one context per density used besides N (same colours); the viewing
  // grid is at the coarsest one (the colours meshed at another density add a fill at it).
  const std::vector<int> colN = colourSamples(s, ctx, ncol, options);
  std::vector<std::unique_ptr<VoidContext>> coarse;  // by density, ascending
  for (const int n : colN) {
    if (n == ctx.n) continue;
    bool have = false;
    for (const auto& c : coarse) have = have || c->n == n;
    if (have) continue;
    coarse.push_back(std::make_unique<VoidContext>(makeVoidContext(s, n, options.band_samples)));
    coarse.back()->colour = ctx.colour;
  }
  std::sort(coarse.begin(), coarse.end(),
            [](const std::unique_ptr<VoidContext>& a, const std::unique_ptr<VoidContext>& b) {
              return a->n < b->n;
            });
  auto contextOf = [&](int n) -> const VoidContext& {
    for (const auto& c : coarse)
      if (c->n == n) return *c;
    return ctx;
  };
  const VoidContext& viewCtx = coarse.empty() ? ctx : *coarse.front();
  res.grid_samples_per_cell = viewCtx.n;
  // The viewing grid: the union of the colours' fills as they are meshed (the same bytes as
  // one fill of all voids, without computing every distance twice), or one fill when there is
  // nothing to mesh.
  const bool merge_view = options.build_grid && options.build_mesh && ncol > 0;
  ViewingUnion view;
  if (merge_view) {
    view.grid = openvdb::FloatGrid::create(float(ctx.band));
  } else if (options.build_grid) {
    res.grid = fillVoidGrid(ctx, -1);
    finishViewingGrid(ctx, grid.geom, res.grid);
    res.grid_samples_per_cell = ctx.n;
  }
  res.fill_seconds = secondsSince(t0);
  if (!options.build_mesh) return res;
  // The boxes at N (48 bytes a cell) are read again only for a colour meshed at N: when every
  // colour is coarse they are released while the colours are meshed and rebuilt (the same
  // values) by the first colour whose coarse mesh fails.
  const bool fine_used = std::find(colN.begin(), colN.end(), ctx.n) != colN.end();
  std::once_flag fine_boxes;
  if (!fine_used) std::vector<IndexBox>().swap(ctx.box);
  const auto fineContext = [&]() -> const VoidContext& {
    if (!fine_used)
      std::call_once(fine_boxes, [&] {
        ctx.box = makeVoidContext(s, ctx.n, options.band_samples).box;
      });
    return ctx;
  };

  // Colours are independent: meshed in parallel (each also uses TBB inside), merged in colour
  // order, so the result does not depend on the thread count or the order they are meshed in.
  // They are started largest first (most hollow cells; ties: lower colour), each task taking
  // the next colour of that order, so the largest ones do not wait behind small ones.
  std::vector<ColourOut> outs(size_t(std::max(ncol, 0)));
  std::vector<int> order(outs.size());
  {
    std::vector<size_t> cells(outs.size(), 0);
    for (size_t id = 0; id < grid.size(); ++id) {
      if (ctx.hollow[id]) ++cells[size_t(ctx.colour[id])];
    }
    for (size_t c = 0; c < order.size(); ++c) order[c] = int(c);
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return cells[size_t(a)] > cells[size_t(b)]; });
  }
  std::atomic<int> nextColour{0};
  WorkMeter meter(run, "voids", "colours", ncol);  // run_context.h
  tbb::parallel_for(
      tbb::blocked_range<int>(0, ncol, 1),
      [&](const tbb::blocked_range<int>& cr) {
        for (int k = cr.begin(); k != cr.end(); ++k) {
          run.throwIfCancelled();
          const int col = order[size_t(nextColour++)];
          const VoidContext& cc = contextOf(colN[size_t(col)]);
          const bool viewed = merge_view && cc.n == viewCtx.n;
          ColourOut& out = outs[size_t(col)];
          out = meshColour(cc, col, grid.geom, options, viewed ? &view : nullptr);
          if (cc.n != ctx.n && !out.passed) {
            const double fill = out.fill_seconds + out.mesh_seconds;
            out = meshColour(fineContext(), col, grid.geom, options, nullptr);  // as without the rule
            out.fill_seconds += fill;
          }
          out.dev *= double(options.samples_per_cell) / double(out.n);  // in samples of N
          if (merge_view && !viewed) {
            const VoidClock::time_point tv = VoidClock::now();
            const openvdb::FloatGrid::Ptr g = fillVoidGrid(viewCtx, col, false);
            std::lock_guard<std::mutex> lock(view.mutex);
            mergeVoidGridMin(view.grid.get(), *g);
            out.fill_seconds += secondsSince(tv);
          }
          meter.add(1);
        }
      },
      tbb::simple_partitioner());
  if (merge_view) {
    const VoidClock::time_point tp = VoidClock::now();
    openvdb::tools::pruneLevelSet(view.grid->tree());
    finishViewingGrid(viewCtx, grid.geom, view.grid);
    res.grid = view.grid;
    res.fill_seconds += secondsSince(tp);
  }
  bool allClosed = true;
  for (const ColourOut& out : outs) {  // fill / mesh seconds: summed over colours (CPU-like)
    res.fill_seconds += out.fill_seconds;
    res.mesh_seconds += out.mesh_seconds;
    res.fallbacks += out.fallback ? 1 : 0;
    res.coarse_colours += out.n != ctx.n ? 1 : 0;
    allClosed = allClosed && out.closed;
    res.degenerate_triangles += out.degenerate;
    res.max_deviation_samples = std::max(res.max_deviation_samples, out.dev);
    res.shells += out.shells;
    res.mesh.append(out.world);
  }
  res.triangles = res.mesh.triangles.size();
  res.closed = allClosed;
  return res;
}

size_t snapSmallVoids(Structure* s, double tau_min, double min_width) {
  size_t n = 0;
  for (size_t c = 0; c < s->off.size(); ++c) {
    auto& o = s->off[c];
    if (!s->hasVoid(c)) continue;
    bool ghost = false;
    for (double v : o) ghost = ghost || v <= tau_min;
    if (ghost) continue;
    const double w = std::min({1 - o[0] - o[1], 1 - o[2] - o[3], 1 - o[4] - o[5]});
    if (w >= min_width) continue;
    if (w < 0.5 * min_width || 0.5 * (1 - min_width) <= tau_min) {
      o.fill(0.5);
    } else {
      for (int a = 0; a < 3; ++a) {
        const double wa = 1 - o[2 * a] - o[2 * a + 1];
        if (wa < min_width) o[2 * a] = o[2 * a + 1] = 0.5 * (1 - min_width);
      }
    }
    ++n;
  }
  return n;
}

int autoSamplesPerCell(double tau_min) {
  // The thinnest wall between two voids (2 tau_min) gets at least 1.5 samples where 4 or 8
  // suffice, else 16. Powers of two line up with volumeToMesh's adaptive merge blocks (2, 4, 8
  // voxels).
  for (int n : {4, 8})
    if (2.0 * tau_min * n >= 1.5) return n;
  return 16;
}

}  // namespace sfcarve
