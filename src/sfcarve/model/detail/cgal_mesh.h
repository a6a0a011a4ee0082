// A CGAL Surface_mesh to plain arrays, for the two translation units that include CGAL
// (repair_cgal.cc, hull_cgal.cc); include it after CGAL's Surface_mesh.h there only.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace sfcarve::detail {

// Vertices and triangles in index order (garbage collected first), so the conversion is
// deterministic; faces that are not triangles are skipped.
template <class SurfaceMesh>
void surfaceMeshToArrays(SurfaceMesh m, std::vector<Eigen::Vector3d>* vertices,
                         std::vector<std::array<int32_t, 3>>* triangles) {
  m.collect_garbage();
  vertices->reserve(vertices->size() + m.number_of_vertices());
  for (const auto v : m.vertices()) {
    const auto& p = m.point(v);
    vertices->emplace_back(p.x(), p.y(), p.z());
  }
  triangles->reserve(triangles->size() + m.number_of_faces());
  for (const auto f : m.faces()) {
    std::array<int32_t, 3> t{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(m.halfedge(f), m)) {
      if (k < 3) t[size_t(k)] = int32_t(v.idx());
      ++k;
    }
    if (k == 3) triangles->push_back(t);
  }
}

}  // namespace sfcarve::detail
