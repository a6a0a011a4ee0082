// The first stages shared by `voxelize` and `carve`: read the model (mesh or .vdb level set),
// build the shell level set and classify the lattice.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "sfcarve/base_cut.h"
#include "sfcarve/estimate.h"
#include "sfcarve/lattice.h"
#include "sfcarve/mesh_io.h"
#include "sfcarve/moments.h"
#include "sfcarve/shell.h"

namespace sfcarve {

struct PrepareOptions {
  MeshReadOptions read;    // --up --scale --units (meshes and .vdb level sets alike)
  std::string grid_name;   // --grid: level set to use from a .vdb input ("" = first)
  ShellOptions shell;      // --voxel --shell
  LatticeOptions lattice;  // --cell --alpha
  double target_cells = 30000;  // used when lattice.cell_mm == 0
  double min_auto_cell_mm = 0;  // the automatic cell is at least this, mm (0 = no bound)
  BaseCutOptions base_cut;      // --base-cut: cut flat at lowest z + depth first (0 = none)
  WorkLimits limits;       // --max-cells --max-voxels: refused before any allocation
  bool IsValid(std::string* error) const;
};

struct PrepareResult {
  std::string name;           // input file stem, for output names
  TriMesh outer;              // outer surface, world mm (input mesh, or rebuilt)
  bool outer_rebuilt = false;
  Moments body;               // exact moments of `outer`
  ShellResult shell;
  LatticeResult lattice;
  double cell_mm = 0.0;
  std::vector<std::string> warnings;
  bool base_cut_applied = false;  // base_cut holds the cut figures (its mesh is `outer`)
  BaseCutResult base_cut;         // mesh left empty; see base_cut.h
  double read_seconds = 0.0;
};

using StageCallback = std::function<void(const std::string& stage, double seconds)>;

// Throws Error(kBadInput) for unreadable/degenerate input and for a model with no carvable
// cell (smaller than one cell after the shell); Error(kBadOptions) for bad options.
PrepareResult prepare(const std::string& path, const PrepareOptions& options,
                      const StageCallback& on_stage = nullptr);

}  // namespace sfcarve
