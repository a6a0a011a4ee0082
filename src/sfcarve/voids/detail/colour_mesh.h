// The meshing of one colour of voids (voids_mesh.cc), for meshVoids (voids.cc): fill the colour's
// grid, mesh it down the fallback ladder, the output form (voids.h, "Method").
#pragma once
#include <openvdb/openvdb.h>

#include <chrono>
#include <cstddef>
#include <mutex>

#include "sfcarve/core/mesh.h"
#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/voids/void_sdf.h"
#include "sfcarve/voids/voids.h"

namespace sfcarve {

using VoidClock = std::chrono::steady_clock;
inline double secondsSince(VoidClock::time_point t0) {
  return std::chrono::duration<double>(VoidClock::now() - t0).count();
}

// One colour's result.
struct ColourOut {
  TriMesh world;
  size_t degenerate = 0, shells = 0;
  bool closed = false, fallback = false;
  bool passed = false;  // the ladder's first try passed every check
  int n = 0;  // samples per cell edge of the colour's grid
  double dev = 0.0, fill_seconds = 0.0, mesh_seconds = 0.0;
};

// The all-voids viewing grid built from the colours' fills (mergeVoidGridMin), one at a time.
struct ViewingUnion {
  openvdb::FloatGrid::Ptr grid;
  std::mutex mutex;
};

// Fills colour `col`'s grid (merged into *view when not null) and meshes it down the ladder:
// the first try that is closed, oriented, inward, non-degenerate and within the deviation limit
// (all checked on the float32 form) is taken; if none is, the choice of voids.h. The grid has
// ctx.n samples per cell edge (options.samples_per_cell, or fewer: the local density of
// voids.h, with the deviation limit scaled to the same distance); out.dev is in ctx's samples.
ColourOut meshColour(const VoidContext& ctx, int col, const LatticeGeometry& geom,
                     const VoidMeshOptions& options, ViewingUnion* view);

}  // namespace sfcarve
