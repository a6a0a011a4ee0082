// The repair stage: a read mesh -> the surface of the solid a slicer prints (docs/method.md
// section 3, step 1). A slicer prints the union of the shells a file holds; downloaded and
// scanned models hold flipped patches, duplicated shells, shells pushed into each other, holes
// and stray non-manifold pieces. Everything measured later (body moments, shell level set,
// contact, the written outer surface) comes from the one mesh made here.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/run_context.h"

namespace sfcarve {

struct RepairOptions {
  // Voxel of the level set from which the parts that cannot be repaired as meshes are rebuilt,
  // mm, >= 0 (0: 1/200 of the largest side of the bounding box). The rebuilt part is decimated
  // with every vertex within a quarter of this of the level set's surface.
  double voxel_mm = 0.0;
  // A closed shell that intersects itself keeps its own triangles when its volume (divergence
  // theorem) is within this fraction of its level set's volume (the self-intersection is local
  // and counts no volume twice); otherwise it is rebuilt from the level set. In [0, 1).
  double self_intersection_volume_tol = 0.003;
  // Open pieces whose holes cannot be closed are dropped (with a warning) when their area is
  // at most this fraction of the whole surface; larger ones are an error. In [0, 1).
  double max_dropped_area_fraction = 0.01;
  // Hole loops with more edges than this are filled without CGAL's cubic fallback (its time
  // grows with the cube of the loop's length), >= 3.
  size_t max_cubic_hole_edges = 200;
  bool IsValid(std::string* error) const;
};

struct RepairResult {
  TriMesh mesh;          // closed, consistently outward-oriented, shells pairwise disjoint
  bool changed = false;  // false: no defect found and `mesh` is the input, unchanged
  size_t input_triangles = 0;
  size_t cancelled_triangles = 0;   // pairs on the same three points, opposite orientation
  size_t duplicate_triangles = 0;   // exact duplicates (same points) and repeated-point ones
  bool reoriented = false;          // orientation made consistent (some faces flipped)
  size_t flipped_shells = 0;        // inside-out shells turned outward
  size_t holes_filled = 0;
  size_t hole_edges = 0;            // border edges of the filled holes
  size_t dropped_pieces = 0;        // zero-volume sheets and small unclosable pieces
  size_t unions = 0;                // overlapping shells merged by corefinement
  size_t level_set_parts = 0;       // parts rebuilt from the level set
  size_t level_set_triangles = 0;   // triangles of those parts in `mesh`
  size_t self_intersecting_kept = 0;  // closed shells with local self-intersections, kept
  double voxel_mm = 0.0;            // the level set's voxel (RepairOptions::voxel_mm resolved)
  std::vector<std::string> warnings;  // one line per repair made
  double seconds = 0.0;
};

// Steps (each only where it is needed; a closed, oriented mesh whose shells are disjoint and
// do not intersect themselves is returned unchanged):
//   1. soup: cancelling pairs (zero-thickness fins) dropped, then CGAL repair_polygon_soup
//      (duplicate points and triangles), orient_polygon_soup (consistent orientation per
//      connected piece; non-manifold edges and vertices split), stitch_borders;
//   2. holes closed per piece (CGAL triangulate_hole); zero-volume pieces dropped;
//   3. each closed shell: inside out -> flipped, unless it lies inside another shell (a void);
//      a shell that intersects itself and counts volume twice is rebuilt from the level set;
//   4. overlapping shells -> their union (CGAL corefine_and_compute_union), or, where a shell
//      intersects itself or the union is not manifold, the level set of that group only
//      (meshToVolume's flood fill is a union), decimated (decimateWithin).
// Throws Error(kBadInput) naming the defect when a piece cannot be closed ("412 boundary edges
// in 9 holes, the largest 30 mm across: cannot be closed") or nothing solid is left;
// Error(kBadOptions) for invalid options. `run`: polled for a cancel between the steps.
RepairResult repairMesh(const TriMesh& mesh, const RepairOptions& options = {},
                        const RunContext& run = RunContext());

// The level-set surface of the union of the given closed (or nearly closed) meshes at `voxel_mm`:
// meshToVolume, volumeToMesh, made manifold and decimated with every vertex within
// max_distance_mm of the level set's surface. Outward oriented, closed.
TriMesh levelSetUnion(const std::vector<const TriMesh*>& parts, double voxel_mm,
                      double max_distance_mm, const RunContext& run = RunContext());

}  // namespace sfcarve
