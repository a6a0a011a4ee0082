// The CGAL (Polygon Mesh Processing, Surface Mesh Simplification) operations of the repair
// stage (repair.h), behind plain TriMesh functions so that CGAL's headers are compiled in one
// translation unit only (repair_cgal.cc). Internal to sfcarve_model.
#pragma once
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "sfcarve/core/mesh.h"

namespace sfcarve::detail {

// A triangle soup made one oriented polygon mesh: exact duplicate points merged, polygons with
// a repeated point and duplicate polygons (same points, either orientation) dropped
// (repair_polygon_soup), every edge-connected piece oriented consistently (orient_polygon_soup,
// which duplicates the points of non-manifold edges and vertices), then borders that meet
// again stitched (stitch_borders). The result is a valid 2-manifold with border, possibly open.
struct OrientedSoup {
  TriMesh mesh;
  size_t duplicate_polygons = 0;  // dropped by repair_polygon_soup (with degenerate ones)
  bool points_duplicated = false;  // orient_polygon_soup had to split non-manifold points
  size_t stitched = 0;            // border halfedge pairs stitched
};
OrientedSoup orientSoup(const TriMesh& soup);

// One hole of a component: its border loop, filled or not.
struct HoleFill {
  size_t edges = 0;        // border edges of the loop
  double extent_mm = 0.0;  // largest side of the loop's bounding box
  bool filled = false;
};
// Fills every hole of `mesh` (an oriented 2-manifold, orientSoup's output): each border cycle,
// split where it passes one position twice (two holes at a point orient_polygon_soup split),
// is closed by triangulate_hole_polyline (2D constrained Delaunay when the loop is nearly
// planar, else a 3D Delaunay search space; no point is added). The patches use the loop's own
// vertices, so a split point's copies must be welded afterwards. Loops of more than
// max_cubic_edges edges skip the cubic fallback. Returns one entry per loop.
std::vector<HoleFill> fillHoles(TriMesh* mesh, size_t max_cubic_edges = 200);

// does_self_intersect of a triangle mesh (an oriented 2-manifold).
bool selfIntersects(const TriMesh& mesh);

// Whether two closed meshes intersect, or one lies inside the other (do_intersect with the
// bounded sides tested).
bool meshesOverlap(const TriMesh& a, const TriMesh& b);

// Whether point p lies inside the closed mesh (Side_of_triangle_mesh; on the boundary counts).
bool insideClosed(const TriMesh& mesh, const Eigen::Vector3d& p);

// corefine_and_compute_union of two closed, outward-oriented meshes without self-intersections.
// Returns false when the union is not a manifold mesh (then *out is not set).
bool unionOf(const TriMesh& a, const TriMesh& b, TriMesh* out);

// Edge-collapse decimation (Lindstrom-Turk cost and placement) in which no vertex moves
// farther than max_distance from the input surface (Bounded_distance_placement). `mesh` must
// be a closed oriented 2-manifold. Deterministic.
TriMesh decimateWithin(const TriMesh& mesh, double max_distance);

}  // namespace sfcarve::detail
