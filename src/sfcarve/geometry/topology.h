// Edge-based topology of a triangle mesh: closedness, orientation, shells. Mesh only.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sfcarve/core/mesh.h"

namespace sfcarve {

struct ShellInfo {
  std::vector<int32_t> triangles;  // triangle ids of this connected component (edge-connected)
  double signed_volume_mm3 = 0.0;  // divergence theorem; > 0 outward facing
  bool is_void = false;            // inward facing (negative signed volume)
};

struct MeshTopology {
  size_t boundary_edges = 0;        // edges used by exactly one triangle
  size_t nonmanifold_edges = 0;     // edges used by more than two triangles
  size_t misoriented_edges = 0;     // edges used twice in the same direction
  size_t degenerate_triangles = 0;  // repeated vertex index or zero area
  std::vector<ShellInfo> shells;    // sorted by first triangle id
  bool closed() const { return boundary_edges == 0 && nonmanifold_edges == 0; }
  bool oriented() const { return misoriented_edges == 0; }
  size_t voidShells() const;
};

// The mesh must be indexed (shared vertices); see weldVertices for triangle soups.
MeshTopology analyzeTopology(const TriMesh& mesh);

// Merges vertices whose positions are equal (tol_mm <= 0) or within tol_mm of an earlier kept
// vertex (weldPoints in mesh_cleanup.h), drops triangles with a repeated vertex. Deterministic:
// kept vertices in order of first occurrence.
TriMesh weldVertices(const TriMesh& mesh, double tol_mm = 0.0);

}  // namespace sfcarve
