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
#include <array>
#include <iterator>
#include <map>
#include <utility>

#include "sfcarve/model/detail/cgal_mesh.h"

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

// A TriMesh as a Surface_mesh: vertex i is vertex i. A soup that is not a valid polygon mesh
// (a non-manifold point, which welding the copies of split points can make) is oriented first,
// which appends copies of such points after the others (and may flip triangles).
Mesh toMesh(const TriMesh& m) {
  std::vector<Point> points;
  std::vector<std::vector<size_t>> polygons;
  toSoup(m, &points, &polygons);
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons)) PMP::orient_polygon_soup(points, polygons);
  Mesh out;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, out);
  return out;
}

// Vertices and faces in index order (garbage collected first), so the conversion is
// deterministic.
TriMesh fromMesh(Mesh m) {
  TriMesh out;
  surfaceMeshToArrays(std::move(m), &out.vertices, &out.triangles);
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
  const Mesh m = toMesh(*mesh);  // vertex i of m is vertex i of *mesh
  if (m.number_of_vertices() != mesh->vertices.size() ||
      m.number_of_faces() != mesh->triangles.size())
    *mesh = fromMesh(m);  // it had to be oriented again: the patches are added to that
  std::vector<Mesh::Halfedge_index> cycles;
  PMP::extract_boundary_cycles(m, std::back_inserter(cycles));
  std::vector<HoleFill> holes;
  for (const auto h : cycles) {
    // The border cycle: each border halfedge s -> t with the third point of the face across it.
    std::vector<int32_t> loop;
    std::vector<Point> third;
    for (const auto e : CGAL::halfedges_around_face(h, m)) {
      loop.push_back(int32_t(m.source(e).idx()));
      third.push_back(m.point(m.target(m.next(m.opposite(e)))));
    }
    // A cycle that passes one position twice goes around two holes meeting at a non-manifold
    // point (orient_polygon_soup gave the point one copy per piece): split it there into
    // simple loops, each filled on its own.
    std::vector<std::vector<size_t>> loops;
    std::vector<size_t> stack;  // positions in `loop`
    std::map<std::array<double, 3>, size_t> at;  // point -> index in `stack`
    auto key = [&](size_t k) {
      const Point& p = m.point(Mesh::Vertex_index(uint32_t(loop[k])));
      return std::array<double, 3>{p.x(), p.y(), p.z()};
    };
    for (size_t k = 0; k < loop.size(); ++k) {
      const auto it = at.find(key(k));
      if (it != at.end()) {
        const size_t j = it->second;
        std::vector<size_t> sub(stack.begin() + long(j) + 1, stack.end());
        sub.insert(sub.begin(), k);  // closes on this copy: its border edge leaves it
        for (size_t q = j + 1; q < stack.size(); ++q) at.erase(key(stack[q]));
        stack.resize(j + 1);
        stack[j] = k;  // the chain goes on from this copy
        loops.push_back(std::move(sub));
        continue;
      }
      at[key(k)] = stack.size();
      stack.push_back(k);
    }
    loops.push_back(std::move(stack));
    for (const auto& sub : loops) {
      HoleFill f;
      f.edges = sub.size();
      CGAL::Bbox_3 box;
      std::vector<Point> pts, thirds;
      for (const size_t k : sub) {
        pts.push_back(m.point(Mesh::Vertex_index(uint32_t(loop[k]))));
        thirds.push_back(third[k]);
        box += pts.back().bbox();
      }
      f.extent_mm = std::max({box.xmax() - box.xmin(), box.ymax() - box.ymin(),
                              box.zmax() - box.zmin()});
      if (sub.size() >= 3) {
        std::vector<CGAL::Triple<int, int, int>> patch;
        try {
          PMP::triangulate_hole_polyline(
              pts, thirds, std::back_inserter(patch),
              CGAL::parameters::use_2d_constrained_delaunay_triangulation(true)
                  .do_not_use_cubic_algorithm(sub.size() > max_cubic_edges));
        } catch (const std::exception&) {
          patch.clear();  // not filled
        }
        // The patch's faces run along the border halfedges (s -> t): flip when they do not.
        const int n = int(sub.size());
        bool flip = false;
        for (const auto& t : patch) {
          const int v[3] = {t.first, t.second, t.third};
          bool found = false;
          for (int c = 0; c < 3 && !found; ++c) {
            const int a = v[c], b = v[(c + 1) % 3];
            if ((a + 1) % n == b) found = true, flip = false;
            if ((b + 1) % n == a) found = true, flip = true;
          }
          if (found) break;
        }
        for (const auto& t : patch) {
          const int32_t a = loop[sub[size_t(t.first)]], b = loop[sub[size_t(t.second)]],
                        c = loop[sub[size_t(t.third)]];
          mesh->triangles.push_back(flip ? std::array<int32_t, 3>{a, c, b}
                                         : std::array<int32_t, 3>{a, b, c});
        }
        f.filled = !patch.empty();
      }
      holes.push_back(f);
    }
  }
  return holes;
}

// CGAL reports a violated precondition or an impossible construction by an exception: each
// function below answers conservatively then (intersects, no union, not decimated).
bool selfIntersects(const TriMesh& mesh) {
  try {
    return PMP::does_self_intersect(toMesh(mesh));
  } catch (const std::exception&) {
    return true;
  }
}

bool meshesOverlap(const TriMesh& a, const TriMesh& b) {
  try {
    return PMP::do_intersect(toMesh(a), toMesh(b),
                             CGAL::parameters::do_overlap_test_of_bounded_sides(true));
  } catch (const std::exception&) {
    return true;
  }
}

bool insideClosed(const TriMesh& mesh, const Eigen::Vector3d& p) {
  try {
    const Mesh m = toMesh(mesh);
    CGAL::Side_of_triangle_mesh<Mesh, Kernel> side(m);
    return side(Point(p.x(), p.y(), p.z())) != CGAL::ON_UNBOUNDED_SIDE;
  } catch (const std::exception&) {
    return false;
  }
}

bool unionOf(const TriMesh& a, const TriMesh& b, TriMesh* out) {
  try {
    Mesh ma = toMesh(a), mb = toMesh(b), mu;
    if (!PMP::corefine_and_compute_union(ma, mb, mu)) return false;
    *out = fromMesh(std::move(mu));
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

TriMesh decimateWithin(const TriMesh& mesh, double max_distance) {
  Mesh m;
  try {
    m = toMesh(mesh);
  } catch (const std::exception&) {
    return mesh;
  }
  SMS::Count_stop_predicate<Mesh> stop(1);  // until no collapse within the bound is left
  SMS::Bounded_distance_placement<SMS::LindstromTurk_placement<Mesh>, Kernel> placement(
      max_distance);
  try {
    SMS::edge_collapse(m, stop,
                       CGAL::parameters::get_cost(SMS::LindstromTurk_cost<Mesh>())
                           .get_placement(placement));
  } catch (const std::exception&) {
    return mesh;
  }
  return fromMesh(std::move(m));
}

}  // namespace sfcarve::detail
