// Voids to mesh (docs/method.md section 13): the carved hollow boxes of a Structure as (a) an
// OpenVDB signed-distance grid on the sheared lattice grid and (b) a closed, inward-facing
// triangle mesh.
//
// Spaces and units:
//   lattice : u, cell (i,j,k) = [i,i+1]x[j,j+1]x[k,k+1]; world p = origin + A u (mm).
//   index   : x = N u, N = samples_per_cell. Every carved box [i+lo0, i+1-hi0] x ... is an
//             axis-aligned box in index space; cell boundaries are the planes x_a = N k.
//   grid    : OpenVDB voxel v (integer) is the sample at x = v + 1/2, so NO sample lies on a
//             cell boundary. (Parts of an opened face that the neighbour's box does not cover
//             are void surfaces on a cell boundary; on a sample plane, dual contouring could
//             not place their vertices, see docs/method.md section 13.) Grid transform:
//             p = origin + A (v + 1/2) / N.
//   A box must be wider than one sample on every axis to hold a sample (carve rounds voids
//   narrower than min_void_samples = 2 first); a narrower one may be missing from the mesh.
//   SDF values are distances measured in INDEX units (samples; one sample = 1/N lattice units,
//   roughly edge_mm / N mm in the world but not isotropically so), negative inside the void.
//
// Method:
//   * Cavities: boxes joined through open faces (offset 0 on both sides, both cells hollow, the
//     two cross-sections overlapping with positive area) form one cavity (union-find).
//   * Colours: cavities are greedily coloured (in order of their lowest cell id) so that no two
//     cavities of one colour have cells in each other's 26-neighbourhood. Each colour is sampled
//     into its own grid and meshed by its own volumeToMesh call, so one call never sees two
//     cavities closer than one cell, however thin the wall between them.
//   * The SDF of a union of boxes is evaluated exactly (within the narrow band): outside, the
//     distance to the nearest box; inside, minus the distance to the complement, built from the
//     cell walls (cell minus box, i.e. up to six slabs per hollow cell; whole cells that are not
//     hollow, not carvable or of another colour). A shared open face is therefore interior (no
//     spurious wall where the plain min() union of box SDFs would be exactly 0).
//   * The fill is parallel over 8^3 leaf nodes (TBB); each leaf is written by one task only, so
//     the grids are identical for any thread count.
//   * Each colour mesh: quads split along the 0-2 diagonal, triangles with a repeated vertex
//     dropped, snapped (below), then the output form: points within 1e-3 sample welded; where
//     that joins the two sides of a pinch (a non-manifold edge, or a point whose triangles form
//     more than one fan: two parts of a cavity touching along a box edge or at a corner) those
//     points move 0.02 sample back toward their unsnapped positions; triangles with a repeated
//     point and coincident opposite pairs dropped; collinear caps repaired (the neighbour
//     across the long edge is split at the middle point); planar simplification (below);
//     points mapped
//     to world (double), every coordinate rounded to float32 and equal positions welded, so
//     the mesh is its own float32 form (binary STL, slicers); reversed to face INTO the void.
//     Colours are concatenated in order. A colour's mesh is accepted when (in that float32
//     form) it is closed, 2-manifold (edges), consistently oriented, every shell faces inward,
//     it has no zero-area triangle and no vertex is farther than max_deviation_samples from
//     the union of its boxes. Otherwise it is re-meshed down a ladder: (adaptivity, snap);
//     (adaptivity, snap, with a no-merge mask on the regions whose crossings lie on two
//     parallel planes: steps and fins, up to 3 rounds); (adaptivity, no snap); (0, per-voxel
//     snap); (0, no snap). If no try passes: the first closed, oriented one within the
//     deviation limit; else (features thinner than a sample, e.g. tau_min N < 1) the closed,
//     oriented, non-degenerate one with the smallest deviation; else the last.
//   * Sharp features (snap): volumeToMesh places a vertex at the mean of the edge crossings of
//     its voxel (or merged region, up to 8^3), cutting box corners by up to 2/3 sample (a
//     2.4-sample box loses ~60% of its volume at adaptivity 1). Each vertex is moved to the
//     dual-contouring QEF point of the exact axis-aligned planes crossing its region (per axis:
//     the exact plane when all crossings along that axis agree, else their mean), which
//     restores exact corners, edges and face planes.
//   * Planar simplification (options.simplify): the snapped surface is a union of axis-aligned
//     planar pieces, triangulated at sample resolution. Half-edge collapses u -> w are taken
//     where every triangle around u lies in an axis plane that also contains w (flat regions;
//     straight creases along the crease; never corners or points off the planes), with the
//     link condition, one closed fan at u, orientation kept in the plane and smallest-angle
//     sine >= 1e-3. The surface as a point set does not move (same volume and moments, no new
//     intersections); the points are a subset of the unsimplified ones. An isolated box
//     becomes 12 triangles on its 8 corners.
#pragma once
#include <openvdb/openvdb.h>

#include <cstddef>
#include <string>

#include "sfcarve/mesh.h"
#include "sfcarve/moments.h"
#include "sfcarve/structure.h"

namespace sfcarve {

struct VoidMeshOptions {
  int samples_per_cell = 4;     // N, samples per lattice cell edge, in [2, 32]
  double band_samples = 3.0;    // narrow-band half width (= grid background), index units, in
                                // [2, 8]
  // volumeToMesh adaptivity in [0, 1]. 1.0 merges a flat box face into one quad (6 quads per
  // isolated box, docs/method.md section 13); 0 gives ~54 quads per box at N = 4.
  double adaptivity = 1.0;
  // A colour is re-meshed with lower adaptivity when a vertex lies farther than this from the
  // surface of its union of boxes (index units), in (0, 2].
  double max_deviation_samples = 0.5;
  // Move each vertex onto the exact box planes crossing its voxel block (sharp corners and
  // edges, exact face planes); off = volumeToMesh's averaged points (corners cut by up to
  // 2/3 sample).
  bool snap = true;
  // Planar simplification after snapping: vertices inside flat regions and along straight
  // creases are removed by collapses that keep every triangle in its plane (the surface does
  // not move; see "Planar simplification" in voids.cc). Off: volumeToMesh's triangles.
  bool simplify = true;
  bool build_grid = true;       // also build the all-voids viewing grid ("voids")
  bool build_mesh = true;       // run volumeToMesh
  bool IsValid(std::string* error) const;
};

struct VoidMeshResult {
  // All voids, for viewing (e.g. Blender): name "voids", GRID_LEVEL_SET, background =
  // band_samples, values in index units (see above), transform index -> world
  // p = origin + A (x / N) (an AffineMap). Null when build_grid is false. It holds the exact
  // union SDF of all boxes; walls thinner than a sample are resolved only at sample planes
  // there, so the mesh is NOT extracted from it (it is extracted per colour).
  openvdb::FloatGrid::Ptr grid;
  // Void surfaces, world mm, triangles facing INTO the voids (signed volume < 0), indexed,
  // no unused or duplicated points. Empty when build_mesh is false.
  TriMesh mesh;
  size_t carved_cells = 0;   // cells with a non-empty hollow box
  size_t cavities = 0;       // connected void components (through open faces)
  size_t colours = 0;        // separate SDF grids / volumeToMesh calls
  size_t shells = 0;         // edge-connected components of `mesh`
  size_t triangles = 0;      // mesh.triangles.size()
  size_t fallbacks = 0;      // colours meshed by a later try of the ladder (see above)
  size_t degenerate_triangles = 0;  // zero-area triangles (closed mesh, collinear points)
  bool closed = false;       // mesh closed, 2-manifold and consistently oriented
  double max_deviation_samples = 0.0;  // largest vertex distance to the box surfaces, index units
  double fill_seconds = 0.0;   // SDF sampling (all colour grids and the viewing grid), summed
                               // over colours (meshed in parallel: more than wall time)
  double mesh_seconds = 0.0;   // volumeToMesh + post-processing + checks, summed over colours
  Moments predicted;           // exact moments of the union of the hollow boxes, world mm
};

// Affine index -> world transform of the sheared grid: p = origin + A (x / N).
openvdb::math::Transform::Ptr shearedTransform(const LatticeGeometry& geom, int samples_per_cell);

// Builds the void grid and mesh. Throws Error(kBadOptions) for invalid options and
// Error(kBadInput) when s.off does not match the grid or an offset is outside [0, 1/2].
// Deterministic: identical output for any TBB thread count.
VoidMeshResult meshVoids(const Structure& s, const VoidMeshOptions& options = {});

}  // namespace sfcarve
