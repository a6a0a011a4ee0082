// The one translation unit that includes CGAL (detail/repair_cgal.h): its headers are large and
// slow to compile, so no other file of sfcarve includes them.
#include "sfcarve/model/detail/repair_cgal.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Polygon_mesh_processing/intersection.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_distance_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <algorithm>
#include <iterator>

namespace sfcarve::detail {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;
namespace SMS = CGAL::Surface_mesh_simplification;

void toSoup(const TriMesh& m, std::vector<Point>* points,
            std::vector<std::vector<size_t>>* polygons) {
  points->reserve(m.vertices.size());
  for (const auto& v : m.vertices) points->emplace_back(v.x(), v.y(), v.z());
  polygons->reserve(m.triangles.size());
  for (const auto& t : m.triangles)
    polygons->push_back({size_t(t[0]), size_t(t[1]), size_t(t[2])});
}

// An oriented 2-manifold TriMesh as a Surface_mesh (vertex i is vertex i).
Mesh toMesh(const TriMesh& m) {
  std::vector<Point> points;
  std::vector<std::vector<size_t>> polygons;
  toSoup(m, &points, &polygons);
  Mesh out;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, out);
  return out;
}

// Vertices and faces in index order (garbage collected first), so the conversion is
// deterministic.
TriMesh fromMesh(Mesh m) {
  m.collect_garbage();
  TriMesh out;
  out.vertices.reserve(m.number_of_vertices());
  for (const auto v : m.vertices()) {
    const Point& p = m.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  out.triangles.reserve(m.number_of_faces());
  for (const auto f : m.faces()) {
    std::array<int32_t, 3> t{};
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(m.halfedge(f), m)) {
      if (k < 3) t[size_t(k)] = int32_t(v.idx());
      ++k;
    }
    if (k == 3) out.triangles.push_back(t);
  }
  return out;
}

}  // namespace

OrientedSoup orientSoup(const TriMesh& soup) {
  OrientedSoup r;
  std::vector<Point> points;
  std::vector<std::vector<size_t>> polygons;
  toSoup(soup, &points, &polygons);
  const size_t before = polygons.size();
  PMP::repair_polygon_soup(points, polygons);
  r.duplicate_polygons = before - polygons.size();
  r.points_duplicated = !PMP::orient_polygon_soup(points, polygons);
  Mesh m;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, m);
  r.stitched = PMP::stitch_borders(m);
  r.mesh = fromMesh(std::move(m));
  return r;
}

std::vector<HoleFill> fillHoles(TriMesh* mesh, size_t max_cubic_edges) {
  Mesh m = toMesh(*mesh);
  std::vector<Mesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(m, std::back_inserter(cycles));
  std::vector<HoleFill> holes;
  for (const auto h : cycles) {
    HoleFill f;
    CGAL::Bbox_3 box;
    for (const auto e : CGAL::halfedges_around_face(h, m)) {
      ++f.edges;
      box += m.point(m.target(e)).bbox();
    }
    f.extent_mm = std::max({box.xmax() - box.xmin(), box.ymax() - box.ymin(),
                            box.zmax() - box.zmin()});
    std::vector<Mesh::Face_index> patch;
    PMP::triangulate_hole(m, h, std::back_inserter(patch),
                          CGAL::parameters::do_not_use_cubic_algorithm(f.edges > max_cubic_edges));
    f.filled = !patch.empty();
    holes.push_back(f);
  }
  if (!cycles.empty()) *mesh = fromMesh(std::move(m));
  return holes;
}

bool selfIntersects(const TriMesh& mesh) { return PMP::does_self_intersect(toMesh(mesh)); }

bool meshesOverlap(const TriMesh& a, const TriMesh& b) {
  return PMP::do_intersect(toMesh(a), toMesh(b),
                           CGAL::parameters::do_overlap_test_of_bounded_sides(true));
}

bool insideClosed(const TriMesh& mesh, const Eigen::Vector3d& p) {
  const Mesh m = toMesh(mesh);
  CGAL::Side_of_triangle_mesh<Mesh, Kernel> side(m);
  return side(Point(p.x(), p.y(), p.z())) != CGAL::ON_UNBOUNDED_SIDE;
}

bool unionOf(const TriMesh& a, const TriMesh& b, TriMesh* out) {
  Mesh ma = toMesh(a), mb = toMesh(b), mu;
  if (!PMP::corefine_and_compute_union(ma, mb, mu)) return false;
  *out = fromMesh(std::move(mu));
  return true;
}

TriMesh decimateWithin(const TriMesh& mesh, double max_distance) {
  Mesh m = toMesh(mesh);
  SMS::Count_stop_predicate<Mesh> stop(1);  // until no collapse within the bound is left
  SMS::Bounded_distance_placement<SMS::LindstromTurk_placement<Mesh>, Kernel> placement(
      max_distance);
  SMS::edge_collapse(m, stop,
                     CGAL::parameters::get_cost(SMS::LindstromTurk_cost<Mesh>())
                         .get_placement(placement));
  return fromMesh(std::move(m));
}

}  // namespace sfcarve::detail
