// The triangle mesh type shared by every module.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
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
  // Sum of the triangles' areas, mm^2.
  double area() const;
};

inline double TriMesh::area() const {
  double a = 0;
  for (const auto& t : triangles)
    a += 0.5 * (vertices[size_t(t[1])] - vertices[size_t(t[0])])
                   .cross(vertices[size_t(t[2])] - vertices[size_t(t[0])])
                   .norm();
  return a;
}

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

// Model frame -> input frame (prepare.h): x + origin, per coordinate, leaving x untouched
// where the origin is 0 (so -0.0 stays -0.0 and a model at the origin reports the same bits).
inline double toInputFrame(double x, double origin) { return origin == 0.0 ? x : x + origin; }
template <int N>
Eigen::Matrix<double, N, 1> toInputFrame(const Eigen::Matrix<double, N, 1>& p,
                                         const Eigen::Vector3d& origin) {
  Eigen::Matrix<double, N, 1> q = p;
  for (int i = 0; i < N; ++i) q[i] = toInputFrame(p[i], origin[i]);
  return q;
}
// A copy of `mesh` in the input frame (the mesh itself when origin is zero).
inline TriMesh toInputFrame(const TriMesh& mesh, const Eigen::Vector3d& origin) {
  TriMesh out = mesh;
  if (!origin.isZero())
    for (auto& v : out.vertices) v = toInputFrame<3>(v, origin);
  return out;
}

}  // namespace sfcarve
