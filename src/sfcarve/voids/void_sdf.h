// The void SDF (docs/method.md section 13): the hollow boxes of a Structure in index space, their
// exact union signed distance sampled into OpenVDB grids, exact edge crossings, sharp-feature
// snapping of mesher vertices and extraction of the zero surface. voids.h builds on this.
//
// Spaces and units:
//   lattice : u, cell (i,j,k) = [i,i+1]x[j,j+1]x[k,k+1]; world p = origin + A u (mm).
//   index   : x = N u, N = samples_per_cell. Every carved box [i+lo0, i+1-hi0] x ... is an
//             axis-aligned box in index space; cell boundaries are the planes x_a = N k.
//   grid    : OpenVDB voxel v (integer) is the sample at x = v + 1/2 (kSampleShift), so NO
//             sample lies on a cell boundary. (Parts of an opened face that the neighbour's box
//             does not cover are void surfaces on a cell boundary; with samples on those planes
//             dual contouring could not place their vertices: a concave notch there has a single
//             outside corner sample and its vertex would land inside the void, up to a sample
//             off the surface; see docs/method-notes.md.) World: p = origin + A (v + 1/2) / N.
//   SDF values are distances in INDEX units (samples; one sample = 1/N lattice units, roughly
//   edge_mm / N mm in the world but not isotropically so), negative inside the void.
//   A box must be wider than one sample on every axis to hold a sample; a narrower one may be
//   missing from the mesh (carve first rounds voids narrower than min_void_samples = 2, see
//   snapSmallVoids in voids.h).
//
// Exact union SDF: outside, the distance to the nearest box; inside, minus the distance to the
// complement, built from the cell walls (cell minus box, i.e. up to six slabs per hollow cell;
// whole cells that are not hollow, not carvable or of another colour). A shared open face is
// therefore interior (no spurious wall where the plain min() union of box SDFs would be 0).
#pragma once
#include <openvdb/openvdb.h>

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/geometry/mesh_cleanup.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

// Grid voxel v is the sample at index-space x = v + kSampleShift (see above).
constexpr double kSampleShift = 0.5;

// Floor division for possibly negative a, b > 0.
inline int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// A closed axis-aligned box in index space.
struct IndexBox {
  double lo[3], hi[3];
};

// Squared Euclidean distance from x to the closed box (0 inside).
inline double sqDist(const double x[3], const IndexBox& b) {
  double s = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = std::max(b.lo[a] - x[a], x[a] - b.hi[a]);
    if (d > 0.0) s += d * d;
  }
  return s;
}

// Everything derived from the structure that the fills, snapping and checks need. A `filter`
// argument below selects the boxes of one colour (>= 0) or all boxes (< 0).
struct VoidContext {
  const CellGrid* grid = nullptr;  // not owned
  int n = 4;            // samples per cell
  double band = 3.0;    // narrow-band half width, index units
  int ring = 1;         // neighbourhood radius in cells covering the band: ceil(band / n)
  std::vector<uint8_t> hollow;  // per cell id: the cell has a non-empty box
  std::vector<IndexBox> box;    // per cell id, index units (valid when hollow)
  std::vector<int32_t> colour;  // per cell id, -1 when not hollow (set by the caller)

  // The boxes (of colour `filter`) and the complement pieces within `ring` cells of lattice
  // cell c. Returns false when there is no box.
  bool gather(const Ijk& c, int filter, std::vector<IndexBox>* boxes,
              std::vector<IndexBox>* walls) const;

  // Exact signed distance (index units) to the union of `boxes` at x, given the complement
  // pieces `walls`: outside the distance to the nearest box, inside minus the distance to the
  // complement. Unclamped (-inf when `walls` is empty).
  static double sdf(const double x[3], const std::vector<IndexBox>& boxes,
                    const std::vector<IndexBox>& walls);
};

// The boxes of s at N = samples_per_cell (box = N * ([c + lo, c + 1 - hi] per axis)), hollow
// = s.hasVoid; colours all -1. The caller checks s (grid present, offsets sized). The context
// points to *s.grid, which must outlive it.
VoidContext makeVoidContext(const Structure& s, int samples_per_cell, double band_samples);

// Exact moments (world mm) of the union of the hollow boxes of s (one box per hollow cell,
// disjoint), accumulated about the centre of the grid's bounding box for accuracy: the
// quantity integrals.h calls voidMoments, computed here without that module.
Moments voidBoxMoments(const Structure& s);

// True when sample v (grid index) lies in the interior of the union of the boxes of colour
// `filter`. The sample is strictly inside one cell, so that is its own cell's box.
// Equivalent to sdf(v + kSampleShift) < 0, the classification volumeToMesh uses at isovalue 0.
bool insideSample(const VoidContext& ctx, int filter, const int v[3]);

// Exact crossing coordinate (index space, along axis a) of the union boundary on the unit edge
// from the interior sample `in` (grid index) to the exterior sample in + dir * e_a (dir = +-1),
// clamped to the edge. The edge crosses at most one cell boundary (N >= 2); the union
// continues across it only through an opened face (both boxes reach the boundary) whose far
// box contains the edge's line.
double edgeCrossing(const VoidContext& ctx, int filter, const int in[3], int a, int dir);

// Sharp-feature placement of a mesh vertex at index-space x (dual contouring with the exact,
// axis-aligned planes): in the largest aligned block of dmax, dmax/2, ..., 2 voxels around x
// whose corner samples differ in sign (a region volumeToMesh may have merged into this
// vertex), or else in the voxel of x, each coordinate with crossings along its axis becomes
// the exact plane when all its crossings agree, else their mean (the QEF minimiser for
// axis-aligned normals); other coordinates are kept. x is returned unchanged when no block
// has a crossing. dmax is a power of two, 1 <= dmax <= 8 (the leaf size, the largest region
// OpenVDB merges).
struct SnapInfo {
  int base[3] = {0, 0, 0};  // lowest voxel of the region used
  int d = 0;                // region size in voxels (0: not snapped)
  bool step = false;        // an axis had crossings on more than one plane (a step or fin)
};
Eigen::Vector3d snapVertex(const VoidContext& ctx, int filter, const Eigen::Vector3d& x,
                           int dmax, SnapInfo* info);

// Distance (index units) from index-space x to the surface of the union of the boxes of colour
// `filter`: |sdf| over the boxes near x's cell; +infinity when there is none. `boxes` and
// `walls` are scratch space.
double voidSurfaceDistance(const VoidContext& ctx, int filter, const Eigen::Vector3d& x,
                           std::vector<IndexBox>* boxes, std::vector<IndexBox>* walls);

// The same distance, with the boxes and walls of the last cell kept in *scratch and reused
// while consecutive calls fall in the same cell (same filter); identical results.
struct SurfaceScratch {
  std::vector<IndexBox> boxes, walls;
  Ijk cell = Ijk::Zero();
  int filter = 0;
  bool valid = false;  // boxes/walls/has hold the gather of (cell, filter)
  bool has = false;    // the gather found a box
};
double voidSurfaceDistance(const VoidContext& ctx, int filter, const Eigen::Vector3d& x,
                           SurfaceScratch* scratch);

// Samples the SDF of the boxes of colour `filter` into a new grid with an identity (index)
// transform, background +band: active voxels where |sdf| < band, inactive -band deeper inside
// (pruned). Classed GRID_LEVEL_SET because volumeToMesh then faces polygons into the negative
// region (the void); its values are samples on a sheared map, so a grid written for viewing
// should be re-classed (voids.cc does). Parallel over 8^3 leaf nodes (TBB), each written by one
// task: identical for any thread count. prune = false: leaves all voxels in the touched leaves
// (for mergeVoidGridMin; prune with openvdb::tools::pruneLevelSet afterwards).
openvdb::FloatGrid::Ptr fillVoidGrid(const VoidContext& ctx, int filter, bool prune = true);

// Adds the unpruned fill `src` of one colour into `dst` (an unpruned union of other colours'
// fills, background +band): per voxel the smaller value, active when the smaller one is (on a
// tie, when either is). Outside the voids the union's distance is the smallest colour's;
// inside a void of colour k only colour k is negative, and its distance to the complement of
// its own colour equals the distance to the complement of all voids (the nearest point of a
// cell of another colour, which would be a wall for colour k, always lies on a wall of the
// union too: two cavities do not touch). So merging every colour's fill gives the bytes of
// fillVoidGrid(ctx, -1, false) (tests/voids_test.cc checks this), in any order.
void mergeVoidGridMin(openvdb::FloatGrid* dst, const openvdb::FloatGrid& src);

// A mesh in index space.
struct IndexMesh {
  std::vector<Eigen::Vector3d> xs;  // index-space points (sample positions, x = v + 1/2)
  TriangleList tris;
};

// Runs volumeToMesh at isovalue 0 (with `no_merge` as adaptivity mask when given), splits quads
// (0,1,2) + (0,2,3), merges exactly equal points, drops triangles with a repeated point, numbers
// points by first use (no unused points). Level-set polygons face into the negative region,
// i.e. into the void. Order follows the mesher's (deterministic) order.
IndexMesh extractIndexMesh(const openvdb::FloatGrid& grid, double adaptivity,
                           const openvdb::BoolTree::ConstPtr& no_merge);

}  // namespace sfcarve
