// Reading level sets from .vdb files and writing sfcarve's grids with metadata.
#pragma once
#include <openvdb/openvdb.h>

#include <string>

#include "sfcarve/structure.h"

namespace sfcarve {

// Reads a level-set FloatGrid: the one named `grid_name`, or (empty name) the first FloatGrid
// whose class is level set. Throws Error(kBadInput) naming the problem: unreadable file, no
// such grid, not a float grid, not a level set, non-uniform voxels.
openvdb::FloatGrid::Ptr readLevelSet(const std::string& path, const std::string& grid_name = "");

// The `cells` grid: one voxel per carvable cell on the lattice's affine transform, index
// (i,j,k) -> world centre of cell (i,j,k) = origin + A (i+1/2, j+1/2, k+1/2); value = the
// cell's mean wall offset (uniform tau; 0.5 = solid) in lattice units. Background 0.5.
openvdb::FloatGrid::Ptr makeCellsGrid(const Structure& s);

// The transform u -> origin + A u / samples (docs/method.md section 2.3, "sheared grid").
openvdb::math::Transform::Ptr latticeTransform(const LatticeGeometry& g, int samples_per_cell,
                                               double index_offset = 0.0);

// Adds sfcarve's metadata (alpha, cell size, origin, units, version, lattice basis) to `meta`.
void addLatticeMetadata(openvdb::MetaMap& meta, const LatticeGeometry& g);

// Writes the grids atomically (temporary + rename). Throws Error(kIo).
void writeVdb(const std::string& path, const openvdb::GridPtrVec& grids,
              const openvdb::MetaMap& file_meta);

}  // namespace sfcarve
