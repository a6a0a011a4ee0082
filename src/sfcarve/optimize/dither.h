// Ghost-cell dithering (docs/method.md section 9; paper section 3.3, Algorithm 1).
//
// Input: one continuous wall parameter tau per carvable cell (uniform per cell, LATTICE units
// along an edge, in [0, 1/2]) from the continuous solve. Output: a Structure with per-face
// offsets in which every wall is printable (0 = opened, or >= tau_min) and which passes the
// exact support rule (support.h).
//
//   Ghost set G = cells with tau <= tau_min (tau_min = t_min_mm / delta_mm, tauMinFromMm()).
//   The access set A starts with the kept cavities of the previous iteration (see below).
//   For every ghost cell in id order with tau < tau_min / 2 not in A: it is a seed; DFS from it.
//   DFS(Vi): add Vi to A; for each face neighbour Vj of Vi in the fixed order -e0, +e0, -e1,
//   +e1, -e2, +e2: if Vj is carvable, not in A and tau_j < tau_min / 2, open (offset 0 on both
//   sides) every face between Vj and its neighbours in A; keep the opening and DFS(Vj) if every
//   present face stays supported, else close them again (a refusal). Explicit stack, so the
//   order is exactly that of the recursive algorithm.
//   Finally every non-opened wall of every ghost cell gets offset tau_min; other cells keep
//   their uniform tau.
//
// The rule is checked on the FINAL structure during the DFS: every face is present (ghost walls
// will be tau_min > 0, other walls tau > tau_min) except the opened ones, so the last step
// cannot create a floating wall and the output is support-free by construction (and verified
// by the tests with the independent checker isSupportFree()).
//
// Support at the carvable boundary follows the strict rule of support.h (docs/method.md 8.2):
// openings that would leave a non-carvable cell hanging over the cavity (a tip or an edge) are
// refused like any other.
//
// Cavity memory (docs/method.md section 9): a cavity of `previous` is kept (its opened faces are
// opened again before the DFS and its cells are put in A, so they are not dithered again) unless
// one of its cells now has tau > tau_min / 2. New cells may still merge into a kept cavity
// (their walls to A cells are opened like any other).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/lattice/structure.h"
#include "sfcarve/lattice/support.h"

namespace sfcarve {

// tau_min in lattice units for a minimum printable wall of t_min_mm (perpendicular, mm).
double tauMinFromMm(const LatticeGeometry& geom, double t_min_mm);

struct DitherOptions {
  // Minimum printable own-wall parameter, LATTICE units (0, 1/2]; tauMinFromMm(). The default
  // is 0.25 mm at a 5 mm cell (0.25 / (0.98198 * 5)).
  double tau_min = 0.0509174;
  // Paper's table-2 "naive": every ghost wall = tau_min, nothing opened.
  bool naive = false;
  // Keep the cavities of `previous` (docs/method.md section 9) when it is given.
  bool keep_cavities = true;

  bool IsValid(std::string* error) const;
};

struct DitherResult {
  Structure structure;             // per-face offsets, lattice units
  std::vector<int32_t> cavity;     // per cell: cavity id (0..num_cavities-1) or -1. A cavity is a
                                   // connected component (>= 2 cells) of cells joined by opened
                                   // faces; ids in order of their lowest cell id.
  std::vector<Face> opened_faces;  // every opened face, sorted by faceLess
  double tau_min = 0.0;            // lattice units used

  int64_t num_ghosts = 0;        // |G|
  int64_t num_seeds = 0;         // DFS starts
  int64_t num_opened_faces = 0;  // = opened_faces.size()
  int64_t num_refused = 0;       // refused openings (each refused Vj trial counts once)
  int64_t num_cavities = 0;
  int64_t num_kept_cavities = 0;     // cavities of `previous` re-opened
  int64_t num_dropped_cavities = 0;  // cavities of `previous` dissolved (a cell > tau_min / 2)
  int64_t num_face_evaluations = 0;  // incremental support re-checks (work measure)
  double seconds = 0.0;              // wall time of dither()
};

// Connected components (>= 2 cells) of the cells 0..n-1 joined by `links` (pairs of cell ids,
// e.g. the two sides of every opened face): per cell its cavity id or -1; ids are numbered in
// order of each cavity's lowest cell id; *count = number of cavities.
std::vector<int32_t> labelCavities(size_t n, const std::vector<std::pair<int32_t, int32_t>>& links,
                                   int64_t* count);

// Recomputes d->opened_faces (sorted by faceLess), num_opened_faces, cavity and num_cavities
// from d->structure: an opened face is a face between two carvable cells with material 0 (both
// offsets 0), a cavity a connected component of >= 2 cells joined by opened faces (as dither()
// defines them; labelCavities). Other fields are left alone. Used after editing a dithered
// structure (refine.h) so that it can be passed as `previous` to the next dither().
void relabelCavities(DitherResult* d);

// Dithers `tau` (one value per grid cell, [0, 1/2]) on `grid`. `previous`, when given (and
// options.keep_cavities), is the result of the previous iteration on the same grid.
// Throws Error kBadOptions for invalid options, kBadInput for a tau/grid/previous mismatch.
// Deterministic. `run` is polled for a cancel once per DFS start.
DitherResult dither(const std::shared_ptr<const CellGrid>& grid, const std::vector<double>& tau,
                    const DitherOptions& options, const DitherResult* previous = nullptr,
                    const RunContext& run = RunContext());

}  // namespace sfcarve
