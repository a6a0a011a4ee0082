// Reading level sets from .vdb files and writing sfcarve's grids with metadata.
#pragma once
#include <openvdb/openvdb.h>

#include <string>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

// Every .vdb read goes through readVdbGrids: OpenVDB crashes on some corrupt files (found by
// tools/fuzz), so the whole file is read once in a child process first (isolate.h). Returns
// every grid of the file (`grid_name` empty) or only the one named so (an empty vector when
// there is none). Throws Error(kBadInput) for a missing, empty, corrupt or unreadable file.
openvdb::GridPtrVec readVdbGrids(const std::string& path, const std::string& grid_name = "",
                                 const RunContext& run = RunContext());

// Reads a level-set FloatGrid (through readVdbGrids): the one named `grid_name`, or (empty
// name) the first FloatGrid whose class is level set. Throws Error(kBadInput) naming the
// problem: unreadable file, no such grid, not a float grid, not a level set, non-uniform voxels.
openvdb::FloatGrid::Ptr readLevelSet(const std::string& path, const std::string& grid_name = "",
                                     const RunContext& run = RunContext());

// The `cells` grid: one voxel per carvable cell on the lattice's affine transform, index
// (i,j,k) -> world centre of cell (i,j,k) = origin + A (i+1/2, j+1/2, k+1/2); value = the
// cell's mean wall offset (uniform tau; 0.5 = solid) in lattice units; 0.5 where no cell is.
// `origin_mm` (prepare.h) is added to the transform and the metadata: model -> input frame.
openvdb::FloatGrid::Ptr makeCellsGrid(const Structure& s,
                                      const Eigen::Vector3d& origin_mm = Eigen::Vector3d::Zero());

// `grid` in the input frame: a shallow copy (sharing the tree) whose transform is followed by
// the translation `origin_mm` (prepare.h); `grid` itself when origin_mm is zero.
openvdb::GridBase::Ptr inInputFrame(const openvdb::GridBase::Ptr& grid,
                                    const Eigen::Vector3d& origin_mm);

// The transform u -> origin + A u / samples (docs/method.md section 2.3, "sheared grid").
openvdb::math::Transform::Ptr latticeTransform(const LatticeGeometry& g, int samples_per_cell,
                                               double index_offset = 0.0);

// Adds sfcarve's metadata (alpha, cell size, origin, units, version, lattice basis) to `meta`.
// `origin_mm` shifts the lattice origin written (model -> input frame, prepare.h).
void addLatticeMetadata(openvdb::MetaMap& meta, const LatticeGeometry& g,
                        const Eigen::Vector3d& origin_mm = Eigen::Vector3d::Zero());

// Writes the grids atomically (temporary + rename; the temporary registered in `run`). Throws
// Error(kIo).
void writeVdb(const std::string& path, const openvdb::GridPtrVec& grids,
              const openvdb::MetaMap& file_meta, const RunContext& run = RunContext());

}  // namespace sfcarve
