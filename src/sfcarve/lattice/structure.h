// The carved structure: per-cell, per-face wall offsets on a CellGrid (docs/method.md section 4).
//
// For cell c and axis a (0,1,2 = u1,u2,u3), off[c][2a] is the offset of the hollow box from the
// cell's lower face on that axis and off[c][2a+1] from its upper face, in LATTICE units, each in
// [0, 1/2]. The hollow box is [i+lo0, i+1-hi0] x [j+lo1, j+1-hi1] x [k+lo2, k+1-hi2].
// Uniform tau: all six offsets = tau; tau = 1/2 is solid, 0 is empty. An open face (offset 0 on
// both sides) merges two neighbouring cavities.
#pragma once
#include <array>
#include <limits>
#include <memory>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"

namespace sfcarve {

using FaceOffsets = std::array<double, 6>;  // lo0 hi0 lo1 hi1 lo2 hi2, lattice units

struct Structure {
  std::shared_ptr<const CellGrid> grid;
  std::vector<FaceOffsets> off;  // one per grid cell

  static Structure uniform(std::shared_ptr<const CellGrid> grid, double tau) {
    Structure s;
    s.grid = std::move(grid);
    s.off.assign(s.grid->size(), FaceOffsets{tau, tau, tau, tau, tau, tau});
    return s;
  }
  void setUniform(size_t cell, double tau) { off[cell].fill(tau); }

  // True when the cell has a non-empty hollow box.
  bool hasVoid(size_t cell) const {
    const auto& o = off[cell];
    return o[0] + o[1] < 1.0 && o[2] + o[3] < 1.0 && o[4] + o[5] < 1.0;
  }
  // Material on face F_a(v) (plane u_a = v_a, lowest vertex v) between C(v - e_a) and C(v),
  // in lattice units along a; +infinity when either side is not carvable (shell/solid region).
  double faceMaterial(int axis, const Ijk& v) const {
    Ijk below = v;
    below[axis] -= 1;
    const int32_t cb = grid->find(below), ca = grid->find(v);
    if (cb < 0 || ca < 0) return std::numeric_limits<double>::infinity();
    return off[cb][2 * axis + 1] + off[ca][2 * axis];
  }
};

}  // namespace sfcarve
