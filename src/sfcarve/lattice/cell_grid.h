// The carvable cells of a lattice (the output of lattice classification).
//
// Cells are unit cubes of LATTICE space, named by their lowest corner (i,j,k). Storage is a
// sorted list plus a dense lookup over a bounding box.
#pragma once
#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <vector>

#include "sfcarve/lattice/lattice_geometry.h"

namespace sfcarve {

using Ijk = Eigen::Vector3i;  // lattice cell index (i,j,k)

struct CellGrid {
  LatticeGeometry geom;
  Ijk box_lo = Ijk::Zero();    // lowest cell index covered by `lookup` (inclusive)
  Ijk box_dims = Ijk::Zero();  // number of cells along each axis covered by `lookup`
  std::vector<Ijk> cells;      // carvable cells, sorted lexicographically by (i, j, k)
  std::vector<int32_t> lookup; // dense over the box, x fastest: cell id, or -1 if not carvable

  size_t size() const { return cells.size(); }

  // Cell id of (i,j,k), or -1 when it is not a carvable cell (shell, solid, outside).
  int32_t find(const Ijk& c) const {
    const Ijk r = c - box_lo;
    if (r.x() < 0 || r.y() < 0 || r.z() < 0 || r.x() >= box_dims.x() || r.y() >= box_dims.y() ||
        r.z() >= box_dims.z())
      return -1;
    return lookup[(size_t(r.z()) * box_dims.y() + r.y()) * box_dims.x() + r.x()];
  }
  bool carvable(const Ijk& c) const { return find(c) >= 0; }

  // (Re)builds box_lo/box_dims/lookup from `cells` (sorts cells first, by cellLess,
  // unless they are sorted already).
  void rebuildLookup();
};

// The order of CellGrid::cells: lexicographic by (i, j, k).
inline bool cellLess(const Ijk& a, const Ijk& b) {
  return a.x() != b.x() ? a.x() < b.x() : a.y() != b.y() ? a.y() < b.y() : a.z() < b.z();
}

inline void CellGrid::rebuildLookup() {
  if (!std::is_sorted(cells.begin(), cells.end(), cellLess))
    std::sort(cells.begin(), cells.end(), cellLess);
  if (cells.empty()) {
    box_lo = box_dims = Ijk::Zero();
    lookup.clear();
    return;
  }
  Ijk lo = cells[0], hi = cells[0];
  for (const auto& c : cells) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  box_lo = lo;
  box_dims = hi - lo + Ijk::Ones();
  lookup.assign(size_t(box_dims.x()) * box_dims.y() * box_dims.z(), -1);
  for (size_t n = 0; n < cells.size(); ++n) {
    const Ijk r = cells[n] - box_lo;
    lookup[(size_t(r.z()) * box_dims.y() + r.y()) * box_dims.x() + r.x()] = int32_t(n);
  }
}

}  // namespace sfcarve
