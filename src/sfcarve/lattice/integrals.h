// Closed-form volume moments of lattice boxes (docs/method.md section 5; paper eq. 2-4, app. A).
//
// A lattice box is B = o + A([l1,h1] x [l2,h2] x [l3,h3]) where o = geom.origin (world mm),
// A = geom.A (mm per lattice unit) and the bounds are in LATTICE units. With widths
// w_k = h_k - l_k, mid m_k = (l_k + h_k)/2 and c = o + A m (world mm):
//
//     V            = |det A| w1 w2 w3                                   (mm^3)
//     int p dV     = V c                                                (mm^4)
//     int p p^T dV = V (c c^T + A diag(w1^2, w2^2, w3^2) A^T / 12)       (mm^5)
//
// All results are WORLD-space moments (see moments.h), unless a reference point is given, in
// which case they are the moments of the coordinates q = p - ref (use shiftMoments to convert).
// Computing relative to a nearby reference keeps int q q^T dV well conditioned when the object
// is far from the world origin.
#pragma once
#include <Eigen/Core>

#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

// Moments of the box with lattice-space bounds lo..hi (inclusive corners, lattice units).
// An empty box (any hi_k <= lo_k) gives zero moments. `ref` (world mm) is subtracted from
// every point: the result is the moments of q = p - ref.
Moments boxMoments(const LatticeGeometry& geom, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi, const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Moments of the same region about another reference: given moments of q = p - r0, returns
// moments of q' = p - r1 (i.e. shifted by d = r0 - r1: p' = p + v d, pp' = pp + d p^T + p d^T +
// v d d^T). shiftMoments(m, ref, 0) turns reference-relative moments into world moments.
Moments shiftMoments(const Moments& m, const Eigen::Vector3d& r0, const Eigen::Vector3d& r1);

// World-space centre (mm) of unit cell `cell` (lattice cell (i,j,k) = [i,i+1]x[j,j+1]x[k,k+1]).
Eigen::Vector3d cellCentre(const LatticeGeometry& geom, const Ijk& cell);

// Hollow box of `cell` with uniform offset tau (lattice units, in [0, 1/2]; 0 = empty cell,
// 1/2 = solid, i.e. zero void): box [i+tau, i+1-tau] x [j+tau, j+1-tau] x [k+tau, k+1-tau].
// With w = 1 - 2 tau, D = |det A|, c = cell centre:
//   V = D w^3, P = V c, PP = V c c^T + D w^5 A A^T / 12.
// For tau > 1/2 the result is zero moments (no void).
Moments hollowBoxMoments(const LatticeGeometry& geom, const Ijk& cell, double tau,
                         const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Exact derivative d/dtau of all ten moments of hollowBoxMoments (units per lattice unit):
//   dV = -6 D w^2, dP = dV c, dPP = dV c c^T - (10/12) D w^4 A A^T.
// Zero for tau >= 1/2 (note dV -> 0 as tau -> 1/2: the fully solid cell is stationary).
Moments hollowBoxMomentsDerivative(const LatticeGeometry& geom, const Ijk& cell, double tau,
                                   const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Hollow box of `cell` with per-face offsets (structure.h: lo0 hi0 lo1 hi1 lo2 hi2, lattice
// units): [i+lo0, i+1-hi0] x [j+lo1, j+1-hi1] x [k+lo2, k+1-hi2]. Zero when the box is empty.
Moments hollowBoxMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                         const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

// Volume *v (mm^3) and first moment *p (mm^4, about `ref`) of the same box: the v and p of
// hollowBoxMoments(geom, cell, off, ref), bit for bit (same arithmetic), without the second
// moments. For objectives that read v and p only (the stand goal).
void hollowBoxFirstMoments(const LatticeGeometry& geom, const Ijk& cell, const FaceOffsets& off,
                           const Eigen::Vector3d& ref, double* v, Eigen::Vector3d* p);

// Sum of the hollow-box (void) moments of every cell of `s` (world mm, or relative to `ref`).
// The carved object's moments are body - voidMoments(s). Deterministic (cell order).
// Throws Error(kInternal) when s.off.size() != s.grid->size(); a null grid gives zero.
Moments voidMoments(const Structure& s, const Eigen::Vector3d& ref = Eigen::Vector3d::Zero());

}  // namespace sfcarve
