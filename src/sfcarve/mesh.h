// The triangle mesh type shared by every module.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace sfcarve {

// A triangle soup / indexed mesh in WORLD space, millimetres, +z is the build direction.
// Triangles are counter-clockwise seen from outside (outward normals) for solid shells;
// void shells of our output are reversed (normals point into the void).
struct TriMesh {
  std::vector<Eigen::Vector3d> vertices;          // #V, world mm
  std::vector<std::array<int32_t, 3>> triangles;  // #F, indices into vertices

  bool empty() const { return triangles.empty(); }
  void append(const TriMesh& other, bool flip = false);
  // Axis-aligned bounds; returns false when there are no vertices.
  bool bounds(Eigen::Vector3d* lo, Eigen::Vector3d* hi) const;
};

inline void TriMesh::append(const TriMesh& other, bool flip) {
  const int32_t base = static_cast<int32_t>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (auto t : other.triangles) {
    if (flip) std::swap(t[1], t[2]);
    triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
}

inline bool TriMesh::bounds(Eigen::Vector3d* lo, Eigen::Vector3d* hi) const {
  if (vertices.empty()) return false;
  *lo = *hi = vertices[0];
  for (const auto& v : vertices) {
    *lo = lo->cwiseMin(v);
    *hi = hi->cwiseMax(v);
  }
  return true;
}

}  // namespace sfcarve
