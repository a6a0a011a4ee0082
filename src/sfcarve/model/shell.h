// The shell stage: outer surface -> narrow-band level set (world-aligned voxels) -> the
// eroded interior, the region that may be carved (docs/method.md section 3; paper: 0.5 mm shell).
#pragma once
#include <openvdb/openvdb.h>

#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve {

struct ShellOptions {
  double voxel_mm = 0.0;  // level-set voxel size, mm, >= 0; 0 = autoVoxelSize()
  // Outer wall kept solid (erosion depth), mm, >= 0 (0: the carvable cells may reach the outer
  // surface; the voids still keep the cells' own walls).
  double shell_mm = 0.5;
  // Distances must be exact (not clamped to the band) at least this deep below the eroded
  // surface, mm: the lattice needs one cell's circumradius. 0 = 3 voxels.
  double reach_mm = 0.0;
  // Keep ShellResult::surface. Only the print model's body (carve with a print model that is
  // not solid) reads it after the shell is built. Without it `interior` is made from the
  // surface in place instead of from a copy: one grid less (about 230 MB at a million cells)
  // for the rest of the run, same interior values.
  bool keep_surface = true;
  bool IsValid(std::string* error) const;
};

struct ShellResult {
  openvdb::FloatGrid::Ptr surface;   // SDF of the outer surface, world mm, < 0 inside (null
                                     // unless ShellOptions::keep_surface)
  openvdb::FloatGrid::Ptr interior;  // SDF of the carvable region (= surface + shell_mm), mm
  TriMesh outer;                     // outer surface used for integrals and output, world mm
  bool outer_rebuilt = false;        // true when `outer` was rebuilt from the level set
  bool holes_filled = false;         // true when `outer` is the input with its holes filled
  double voxel_mm = 0.0;
  double interior_volume_mm3 = 0.0;  // voxel estimate of the eroded interior
  double seconds = 0.0;
  std::vector<std::string> warnings;
};

// Voxel size derived from the model and the cell size: a fifth of a cell, at most 1/150 and
// at least 1/1000 of the largest bounding-box side. mm.
double autoVoxelSize(const Eigen::Vector3d& bbox_size_mm, double cell_mm);

// `mesh_ok` says whether the mesh is closed and consistently oriented; when it is not, the
// input with its holes filled (fillHoles: the input's own triangles, a fan per hole) is the
// outer surface if that is closed and oriented (the level set is built from it, so it lies
// on the level set's zero surface); otherwise the outer surface is rebuilt from the level
// set. A warning says which.
// Throws Error(kNothingToCarve) when the shell is thicker than the model (empty interior).
// `run`: meshToVolume polls its cancel state and reports its percentages (run_context.h).
ShellResult buildShell(const TriMesh& mesh, bool mesh_ok, const ShellOptions& options,
                       const RunContext& run = RunContext());

// Closes every boundary loop of an indexed mesh with a fan around the loop's centroid
// (orientation opposite to the loop's triangles). The result feeds meshToVolume only.
TriMesh fillHoles(const TriMesh& mesh);

// Zero isosurface of a level set as a closed, outward-oriented triangle mesh (world mm).
TriMesh levelSetToMesh(const openvdb::FloatGrid& grid, double adaptivity = 0.0);

}  // namespace sfcarve
