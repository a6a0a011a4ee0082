// The one translation unit that includes CGAL's convex hull (detail/hull_cgal.h).
#include "sfcarve/model/detail/hull_cgal.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>
#include <utility>

#include "sfcarve/model/detail/cgal_mesh.h"

namespace sfcarve::detail {

Hull3 convexHull3(const std::vector<Eigen::Vector3d>& points) {
  using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
  using Point = Kernel::Point_3;
  using Mesh = CGAL::Surface_mesh<Point>;
  Hull3 out;
  std::vector<Point> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.emplace_back(p.x(), p.y(), p.z());
  if (pts.size() < 4) return out;
  // Exact predicates: a hull is 3-dimensional only if some four points are not coplanar.
  {
    size_t i = 1;
    while (i < pts.size() && pts[i] == pts[0]) ++i;
    size_t j = i + 1;
    while (j < pts.size() && CGAL::collinear(pts[0], pts[i], pts[j])) ++j;
    size_t k = j + 1;
    while (k < pts.size() && CGAL::coplanar(pts[0], pts[i], pts[j], pts[k])) ++k;
    if (k >= pts.size()) return out;
  }
  Mesh m;
  CGAL::convex_hull_3(pts.begin(), pts.end(), m);
  surfaceMeshToArrays(std::move(m), &out.vertices, &out.triangles);
  return out;
}

}  // namespace sfcarve::detail
