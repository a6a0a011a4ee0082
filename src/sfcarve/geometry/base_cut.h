// The base cut: a model is cut flat at (lowest z + depth) before everything else, so a scan
// whose underside is uneven gets a planar contact region. The mesh is clipped by the
// horizontal plane (the part above is kept) and the section is capped exactly by a planar
// triangulation of its loops (outer loops with their holes: holes are bridged to the outer
// loop, then the polygon is ear-clipped). World mm, +z is the build direction.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"

namespace sfcarve {

struct BaseCutOptions {
  double depth_mm = 0.0;  // cut at (lowest z + depth_mm); 0 = no cut; >= 0 and finite
  bool IsValid(std::string* error) const;
};

struct BaseCutResult {
  TriMesh mesh;                  // the clipped, capped mesh (world mm)
  double depth_mm = 0.0;         // as requested
  double plane_z = 0.0;          // world z of the cut plane, mm
  double removed_volume_mm3 = 0.0;  // volume(input) - volume(result), mm^3
  double cap_area_mm2 = 0.0;     // area of the cap (the new contact region)
  size_t cap_loops = 0;          // section loops capped (outer loops and holes)
  size_t cap_holes = 0;          // of which holes (clockwise seen from above)
  size_t cap_triangles = 0;
};

// Cuts a closed, outward-oriented mesh at (lowest z + depth_mm). Vertices on the plane are
// kept as they are; cut edges get a new vertex at z = plane_z exactly, shared by both
// triangles of the edge. Triangles with no point above the plane are dropped (also those
// lying in it: the cap replaces them). The result is closed and oriented when the input is.
// Throws Error(kNothingToCarve) for a depth that removes the whole model, Error(kBadInput) when
// the section loops do not close (the input is open across the plane).
BaseCutResult cutBase(const TriMesh& mesh, const BaseCutOptions& options);

// Triangulates a planar polygon with holes: `loops` hold xy points; outer loops are
// counter-clockwise, holes clockwise (any nesting). Returns triangles as (loop, index) pairs
// flattened to global indices (loop offsets in the order given), counter-clockwise. Robust
// to collinear and repeated points; every loop vertex is used, so the triangulation matches
// the loops edge for edge. Throws Error(kInternal) when a loop cannot be assigned.
std::vector<std::array<int32_t, 3>> triangulatePolygon(
    const std::vector<std::vector<Eigen::Vector2d>>& loops);

}  // namespace sfcarve
