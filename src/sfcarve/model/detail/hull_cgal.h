// The 3D convex hull of a point set (CGAL convex_hull_3), behind plain Eigen types so that
// CGAL's headers are compiled in one translation unit only (hull_cgal.cc). Internal to
// sfcarve_model (orient.h).
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

namespace sfcarve::detail {

// The hull as a closed triangle mesh: `vertices` are the extreme points (a subset of the
// input, mm), `triangles` index them, counter-clockwise seen from outside (outward normals).
// Coplanar hull facets are triangulated. Empty when the points span no volume (fewer than
// four points not on one plane).
struct Hull3 {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<std::array<int32_t, 3>> triangles;
};
Hull3 convexHull3(const std::vector<Eigen::Vector3d>& points);

}  // namespace sfcarve::detail
