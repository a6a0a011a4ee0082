// Lattice classification: which cells of the sheared rhombohedral lattice lie entirely inside
// the eroded interior (docs/method.md section 3). Parallel over lattice slabs with TBB.
#pragma once
#include <openvdb/openvdb.h>

#include <memory>
#include <string>

#include "sfcarve/core/run_context.h"
#include "sfcarve/lattice/cell_grid.h"

namespace sfcarve {

struct LatticeOptions {
  double cell_mm = 0.0;     // edge length l, mm; 0 = autoCellSize()
  double alpha_deg = 30.0;  // wall angle from vertical, degrees, in (0, 60]
  int max_depth = 3;        // subdivision levels when a cell is close to the boundary
  bool IsValid(std::string* error) const;
};

struct LatticeResult {
  std::shared_ptr<CellGrid> grid;      // carvable cells
  size_t candidates = 0;               // cells tested (the lattice box over the interior)
  double carvable_volume_mm3 = 0.0;    // cells * |det A|
  double seconds = 0.0;
};

// Edge length giving about `target_cells` cells for a body of that volume, rounded to two
// significant digits, mm.
double autoCellSize(double body_volume_mm3, double alpha_deg = 30.0, double target_cells = 30000);

// Circumradius of a cell about its centre, mm (the distance from centre to farthest vertex).
double cellCircumradius(const LatticeGeometry& geom);

// A cell is carvable only when it lies entirely inside the region interior < 0, where
// `interior` is a signed distance (world mm) whose stored values are >= the true distance:
// tested by the 1-Lipschitz bound at the cell centre (minus a trilinear-interpolation margin),
// subdividing cells near the boundary up to max_depth levels. Conservative by construction.
// The lattice origin is the lowest corner of the interior's world bounding box. The result
// does not depend on the thread count. Polls run.throwIfCancelled() once per lattice slab.
LatticeResult classifyCells(const openvdb::FloatGrid& interior, const LatticeOptions& options,
                            const RunContext& run = RunContext());

}  // namespace sfcarve
