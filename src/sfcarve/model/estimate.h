// Work estimate before any allocation: from the model's bounding box, surface area and volume
// and the options, how many lattice cells and level-set voxels a run needs, how much memory
// and roughly how long. prepare() refuses work over the limits within a fraction of a second,
// naming the option value that would fit.
#pragma once
#include <string>

#include "sfcarve/core/mesh.h"

namespace sfcarve {

struct WorkLimits {
  double max_cells = 4e6;       // lattice cells in the body (cells the solver optimises)
  double max_voxels = 3e8;      // narrow-band level-set voxels of the shell stage
  // Memory the run may use, bytes; 0 = MemAvailable of /proc/meminfo (no check if unreadable).
  double max_memory_bytes = 0;
  bool IsValid(std::string* error) const;
};

struct WorkEstimate {
  double cells = 0;         // lattice cells inside the body (~ volume / cell volume)
  double scanned_cells = 0; // lattice cells of the bounding box the classifier visits
  double voxels = 0;        // narrow-band voxels of the surface level set
  double bytes = 0;         // peak memory, bytes (coarse: within a factor of ~2)
  double seconds = 0;       // wall time on one core of a 2020s desktop (coarse)
};

// The estimate for a model with surface `outer` (world mm) and volume `volume_mm3`, a lattice
// of edge `cell_mm` and wall angle `alpha_deg`, voxels of `voxel_mm` and a shell of
// `shell_mm` (the band reaches shell + cell circumradius + a margin inside). Lengths mm.
WorkEstimate estimateWork(const TriMesh& outer, double volume_mm3, double cell_mm,
                          double alpha_deg, double voxel_mm, double shell_mm);

// MemAvailable of /proc/meminfo in bytes, 0 when unknown.
double availableMemoryBytes();

// estimateWork() and the limits: throws Error(kBadOptions) with the estimate and the option
// value that would fit, e.g. "LatticeOptions::cell_mm 0.02 gives ~2.1e+09 cells (>
// WorkLimits::max_cells 4e+06); LatticeOptions::cell_mm 1.3 fits" (the CLI prints flags).
// Also refuses a model so far from the origin (in voxels) that float coordinates of the level
// set cannot resolve a voxel there. `voxel_auto`: the voxel follows the cell (autoVoxelSize,
// shell.h) in the search for a cell size that fits. Returns the estimate.
WorkEstimate checkWorkEstimate(const TriMesh& outer, double volume_mm3, double cell_mm,
                               double alpha_deg, double voxel_mm, double shell_mm,
                               const WorkLimits& limits, bool voxel_auto = false);

}  // namespace sfcarve
