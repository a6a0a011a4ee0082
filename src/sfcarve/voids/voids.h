// Voids to mesh (docs/method.md section 13): the carved hollow boxes of a Structure as (a) a grid of
// their signed distance on the sheared lattice grid, for viewing, and (b) a closed,
// inward-facing triangle mesh. Spaces, units and the exact union-of-boxes SDF: void_sdf.h;
// the mesh clean-up operations (weld, cancelling faces, caps, planar simplification):
// mesh_cleanup.h.
//
// Method:
//   * Cavities: boxes joined through open faces (offset 0 on both sides, both cells hollow, the
//     two cross-sections overlapping with positive area) form one cavity (union-find).
//   * Colours: cavities are greedily coloured (in order of their lowest cell id) so that no two
//     cavities of one colour have cells in each other's 26-neighbourhood. Each colour is sampled
//     into its own grid and meshed by its own volumeToMesh call, so one call never sees two
//     cavities closer than one cell, however thin the wall between them. Colours are meshed in
//     parallel and concatenated in colour order.
//   * Each colour mesh (index space): volumeToMesh's quads split along the 0-2 diagonal,
//     triangles with a repeated point dropped; each vertex snapped onto the exact box planes
//     of its voxel block (snapVertex, void_sdf.h); then the output form: points within 1e-3
//     sample welded; where that joins the two sides of a pinch (a non-manifold edge, or a
//     point whose triangles form more than one fan: two parts of a cavity touching along a box
//     edge or at a corner) those points move 0.02 sample back toward their unsnapped positions
//     (up to 3 times); triangles with a repeated point and cancelling pairs dropped; collinear
//     caps repaired; planar simplification (options.simplify); points mapped to world (double),
//     every coordinate rounded to float32 and equal positions welded, so the mesh is its own
//     float32 form (binary STL, slicers). volumeToMesh already faces the triangles into the
//     void; they are reversed only when det(A) < 0 (a mirroring lattice basis).
//   * A colour's mesh is accepted when (in that float32 form) it is closed, 2-manifold (edges),
//     consistently oriented, every shell faces inward, it has no zero-area triangle and no
//     vertex is farther than max_deviation_samples from the union of its boxes. Otherwise it
//     is re-meshed down a ladder of (adaptivity, snap block): (adaptivity, 8); the same with a
//     no-merge mask on the regions whose crossings lie on two parallel planes (steps and fins;
//     up to 3 re-meshing rounds); (adaptivity, no snap); (0, per-voxel snap); (0, no snap).
//     (Adaptivity 0, the default, starts at per-voxel snap: two tries; snap off leaves out the
//     snapping tries.) If no
//     try passes: the first closed, oriented, inward one within the deviation limit; else
//     (features thinner than a sample, e.g. tau_min N < 1) the closed, oriented, inward,
//     non-degenerate one with the smallest deviation; else the closed, oriented, inward one
//     with the smallest deviation; else the last.
//   * Sharp features (snap): volumeToMesh places a vertex at the mean of the edge crossings of
//     its voxel (or merged region, up to 8^3), cutting box corners by up to 2/3 sample (the
//     2.4-sample box [0.8, 3.2]^3 keeps ~42% of its volume at adaptivity 0, ~13% at
//     adaptivity 1); snapping restores exact corners, edges and face planes.
#pragma once
#include <openvdb/openvdb.h>

#include <cstddef>
#include <string>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

struct VoidMeshOptions {
  int samples_per_cell = 4;     // N, samples per lattice cell edge, in [2, 32]
  // Local sample density: 0 (default), or M >= samples_per_cell, meshes every colour at
  // samples_per_cell. M in [2, samples_per_cell): each colour is meshed at the fewest samples per cell edge among
  // M, 2M, 4M, ... below samples_per_cell that resolves all of its boxes and walls (every box
  // at least kLocalBoxSamples samples wide on every axis; both sides of every wall between two
  // of its boxes (a present face between two hollow cells of the colour) at least
  // kLocalWallSideSamples samples thick, so the sample rows next to the cell face lie inside
  // the wall), else at samples_per_cell; a colour whose coarse mesh does not pass the first
  // try of the ladder is meshed again at samples_per_cell. The deviation limit and the pinch
  // separation stay the same distances (fewer coarse samples). Thin walls thus cost samples
  // only in the colours that have them.
  int min_samples_per_cell = 0;
  double band_samples = 3.0;    // narrow-band half width (= grid background), index units, in
                                // [2, 8]
  // volumeToMesh adaptivity in [0, 1]. 1.0 merges a flat box face into one quad (6 quads per
  // isolated box, docs/method.md section 13); 0 gives one quad per sample square (24 for a tau = 0.2
  // box at N = 4, two samples across). Default 0: after snapping and planar simplification
  // (`simplify`) adaptivity 0 ends with fewer triangles than 1 on every shipped sample, its
  // first try passes (no fallback), and the vertices sit on the boxes (docs/method.md
  // section 13, "Why adaptivity 0").
  double adaptivity = 0.0;
  // A colour is re-meshed down the ladder when a vertex lies farther than this from the
  // surface of its union of boxes (index units), in (0, 2].
  double max_deviation_samples = 0.5;
  // Move each vertex onto the exact box planes crossing its voxel block (sharp corners and
  // edges, exact face planes); off = volumeToMesh's averaged points (corners cut by up to
  // 2/3 sample).
  bool snap = true;
  // Planar simplification after snapping: vertices inside flat regions and along straight
  // creases are removed by collapses that keep every triangle in its plane (the surface does
  // not move; simplifyPlanar in mesh_cleanup.h). Off: volumeToMesh's triangles.
  bool simplify = true;
  bool build_grid = true;       // also build the all-voids viewing grid ("voids")
  bool build_mesh = true;       // run volumeToMesh
  bool IsValid(std::string* error) const;
};

struct VoidMeshResult {
  // All voids, for viewing (e.g. Blender): name "voids", background = band_samples, values =
  // exact signed distance to the union of all boxes in SAMPLES (index units, void_sdf.h),
  // negative inside the voids, transform grid index v -> world p = origin + A (v + 1/2) / N
  // (an AffineMap, shearedTransform). Distances in samples on a sheared map are not world
  // distances, so the grid is classed GRID_UNKNOWN, not level set. Grid metadata saying so
  // (strings unless noted): "value", "sfcarve_sdf_units", "index_to_world", "grid_class_note",
  // "sfcarve_samples_per_cell" (int N), "sfcarve_band_samples" (double), "lattice_origin_mm",
  // "lattice_a1_mm".."lattice_a3_mm" (vec3d, mm). Null when build_grid is false. Walls thinner
  // than a sample are resolved only at sample planes here, so the mesh is NOT extracted from
  // this grid (it is extracted per colour).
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
  size_t coarse_colours = 0;  // colours meshed at fewer than samples_per_cell samples
  int grid_samples_per_cell = 0;  // N of the viewing grid: the coarsest density used
  size_t degenerate_triangles = 0;  // zero-area triangles (closed mesh, collinear points)
  bool closed = false;       // mesh closed, 2-manifold and consistently oriented
  double max_deviation_samples = 0.0;  // largest vertex distance to the box surfaces, samples
                                       // of samples_per_cell
  double fill_seconds = 0.0;   // SDF sampling (all colour grids and the viewing grid), summed
                               // over colours (meshed in parallel: more than wall time)
  double mesh_seconds = 0.0;   // volumeToMesh + post-processing + checks, summed over colours
  Moments predicted;           // exact moments of the union of the hollow boxes, world mm
};

// Affine grid index -> world transform of the sheared sample grid: index v is the sample at
// lattice u = (v + 1/2) / N, world p = origin + A (v + 1/2) / N.
openvdb::math::Transform::Ptr shearedTransform(const LatticeGeometry& geom, int samples_per_cell);

// Builds the void grid and mesh. Throws Error(kBadOptions) for invalid options and
// Error(kBadInput) when s has no grid, s.off does not match the grid or an offset is not in
// [0, 1] (e.g. NaN; the Structure convention is [0, 1/2], larger offsets are meshed as given).
// Deterministic: identical output for any TBB thread count. `run` is polled for a cancel
// before each colour (volumeToMesh takes no interrupter); the colours are counted on a
// WorkMeter.
VoidMeshResult meshVoids(const Structure& s, const VoidMeshOptions& options = {},
                         const RunContext& run = RunContext());

// Rounds the hollow box of every non-ghost cell (all six offsets > tau_min) that is narrower
// than `min_width` lattice units on some axis, so that every void can be meshed faithfully (a
// box must be wider than one sample, void_sdf.h): a box narrower than min_width / 2 on some
// axis, or one whose widened walls 0.5 (1 - min_width) would not exceed tau_min, becomes solid
// (all offsets 1/2); otherwise every axis narrower than min_width is widened to min_width,
// centred in the cell (both offsets 0.5 (1 - min_width), > tau_min). Face material stays > 0
// either way, so the support rule is unaffected. Returns the number of cells changed.
size_t snapSmallVoids(Structure* s, double tau_min, double min_width);

// Samples per cell edge for the thinnest wall between two voids (2 tau_min lattice units): the
// smaller of 4 and 8 that gives it at least 1.5 samples, else 16.
int autoSamplesPerCell(double tau_min);

// The local density rule (VoidMeshOptions::min_samples_per_cell), in samples of the colour's
// grid.
constexpr double kLocalBoxSamples = 2.0;
constexpr double kLocalWallSideSamples = 0.6;

}  // namespace sfcarve
