// The first stages shared by `voxelize` and `carve`: read the model (mesh or .vdb level set),
// build the shell level set and classify the lattice.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "sfcarve/geometry/base_cut.h"
#include "sfcarve/model/estimate.h"
#include "sfcarve/lattice/lattice.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/model/orient.h"
#include "sfcarve/model/repair.h"
#include "sfcarve/model/shell.h"

namespace sfcarve {

struct PrepareOptions {
  MeshReadOptions read;    // --up --scale --units (meshes and .vdb level sets alike)
  std::string grid_name;   // --grid: level set to use from a .vdb input ("" = first)
  RepairOptions repair;    // a mesh input is repaired into the printed solid (repair.h)
  ShellOptions shell;      // --voxel --shell
  LatticeOptions lattice;  // --cell --alpha
  double target_cells = 30000;  // used when lattice.cell_mm == 0
  double min_auto_cell_mm = 0;  // the automatic cell is at least this, mm (0 = no bound)
  OrientOptions orient;         // --orient: the pose, after the repair, before the base cut
  BaseCutOptions base_cut;      // --base-cut: cut flat at lowest z + depth first (0 = none)
  WorkLimits limits;       // --max-cells --max-voxels: refused before any allocation
  bool IsValid(std::string* error) const;
};

// Frames. The "input frame" is that of the input file (after --units --scale --up), mm. A
// model far from the origin is carved in a recentred "model frame": model = input - origin_mm,
// where origin_mm is a round number of mm near the bounding-box centre (so the translation of
// every input vertex is exact in double, and the same model shifted by a round amount carves
// exactly alike). origin_mm is zero for a model within
// kRecentreVoxels voxels of the origin, so such models carve exactly as without the recentring.
// Every figure of PrepareResult and CarveResult (carve.h) is in the model frame; the outputs
// (report.h: mesh, .vdb transforms, JSON) add origin_mm back. With PrepareOptions::orient the
// model frame is the settled one (orient.h): the repaired surface turned by orient.rotation
// about the model frame's origin, and the outputs are in the settled frame.
struct PrepareResult {
  std::string name;           // input file stem, for output names
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();  // input frame = model frame + this
  TriMesh outer;              // outer surface, model frame mm (the repaired input mesh)
  bool outer_rebuilt = false;
  RepairResult repair;        // what the repair stage found and did (its mesh is `outer`)
  OrientResult orient;        // the pose (orient.h); mode kNone: as given
  Moments body;               // exact moments of `outer`
  ShellResult shell;
  LatticeResult lattice;
  double cell_mm = 0.0;
  std::vector<std::string> warnings;
  bool base_cut_applied = false;  // base_cut holds the cut figures (its mesh is `outer`)
  BaseCutResult base_cut;         // mesh left empty; see base_cut.h
  double read_seconds = 0.0;
};

// A model whose bounding box reaches farther than this many voxels from the origin is
// recentred (PrepareResult::origin_mm); float coordinates of the level set resolve ~1e-3
// voxel there.
constexpr double kRecentreVoxels = 16384;

// The recentring translation of a model with bounds [lo, hi] (input frame, mm) and level-set
// voxel `voxel_mm`: zero when the box lies within kRecentreVoxels voxels of the origin;
// otherwise, per axis, c (the box centre) rounded to a multiple of p, the power of ten >= 1 mm
// and >= 4 E (E the largest extent), or zero when |c| <= 4 p. vertex - origin is then exact.
Eigen::Vector3d recentringOrigin(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                 double voxel_mm);

// Throws Error(kBadInput) for unreadable/degenerate input, Error(kNothingToCarve) for a model
// with no carvable cell (a base cut removing it, a shell thicker than it, no cell inside the
// eroded interior), Error(kBadOptions) for bad options. `run`: polled for a cancel, and told
// when each stage ends (RunContext::stageTime: "read", "shell", "lattice").
PrepareResult prepare(const std::string& path, const PrepareOptions& options,
                      const RunContext& run = RunContext());

// The first part of prepare() alone: read, recentre, repair, orient, base cut and the body
// moments (`outer`, `body`, `repair`, `orient`, `base_cut`, `origin_mm`, `warnings`); no
// level set, no lattice. The solid figures of a search (orient_search.h) need no more.
PrepareResult prepareSurface(const std::string& path, const PrepareOptions& options,
                             const RunContext& run = RunContext());

}  // namespace sfcarve
