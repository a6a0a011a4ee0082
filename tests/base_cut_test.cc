// The base cut is exact: the cap lies in the plane, the result is closed and oriented, and
// its volume equals the analytic volume of the clipped solid; sections with holes and
// collinear points are capped loop for loop.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <set>

#include "sfcarve/geometry/base_cut.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "sfcarve/geometry/topology.h"

namespace sfcarve {
namespace {

// The boundary faces of a union of unit voxels: mask(i, j) over nx x ny, extruded nz layers
// (z from 0 to nz, unit voxels, scaled by `s` mm). Closed and outward oriented for masks
// without diagonal-only contacts; every grid vertex is shared (many collinear points).
TriMesh voxelPrism(const std::vector<std::string>& mask, int nz, double s) {
  const int ny = int(mask.size()), nx = int(mask[0].size());
  auto filled = [&](int i, int j, int k) {
    return i >= 0 && j >= 0 && k >= 0 && i < nx && j < ny && k < nz &&
           mask[size_t(ny - 1 - j)][size_t(i)] == '#';
  };
  TriMesh m;
  auto vid = [&](int i, int j, int k) {
    return int32_t((k * (ny + 1) + j) * (nx + 1) + i);
  };
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) m.vertices.emplace_back(i * s, j * s, k * s);
  auto quad = [&](int32_t a, int32_t b, int32_t c, int32_t d) {
    m.triangles.push_back({a, b, c});
    m.triangles.push_back({a, c, d});
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!filled(i, j, k)) continue;
        if (!filled(i - 1, j, k))
          quad(vid(i, j, k), vid(i, j, k + 1), vid(i, j + 1, k + 1), vid(i, j + 1, k));
        if (!filled(i + 1, j, k))
          quad(vid(i + 1, j, k), vid(i + 1, j + 1, k), vid(i + 1, j + 1, k + 1), vid(i + 1, j, k + 1));
        if (!filled(i, j - 1, k))
          quad(vid(i, j, k), vid(i + 1, j, k), vid(i + 1, j, k + 1), vid(i, j, k + 1));
        if (!filled(i, j + 1, k))
          quad(vid(i, j + 1, k), vid(i, j + 1, k + 1), vid(i + 1, j + 1, k + 1), vid(i + 1, j + 1, k));
        if (!filled(i, j, k - 1))
          quad(vid(i, j, k), vid(i, j + 1, k), vid(i + 1, j + 1, k), vid(i + 1, j, k));
        if (!filled(i, j, k + 1))
          quad(vid(i, j, k + 1), vid(i + 1, j, k + 1), vid(i + 1, j + 1, k + 1), vid(i, j + 1, k + 1));
      }
  // Drop unused vertices.
  std::vector<int32_t> map(m.vertices.size(), -1);
  TriMesh out;
  for (auto& t : m.triangles)
    for (auto& v : t) {
      if (map[size_t(v)] < 0) {
        map[size_t(v)] = int32_t(out.vertices.size());
        out.vertices.push_back(m.vertices[size_t(v)]);
      }
      v = map[size_t(v)];
    }
  out.triangles = m.triangles;
  return out;
}

// Every cap triangle (all three vertices at the plane) lies in the plane, and the written
// mesh is closed and oriented with one shell; returns the cap area (from the triangles).
double checkCut(const BaseCutResult& r, const std::string& what) {
  const MeshTopology t = analyzeTopology(r.mesh);
  EXPECT_TRUE(t.closed()) << what << ": " << t.boundary_edges << " boundary, "
                          << t.nonmanifold_edges << " non-manifold edges";
  EXPECT_TRUE(t.oriented()) << what << ": " << t.misoriented_edges << " misoriented";
  EXPECT_EQ(t.degenerate_triangles, 0u) << what;
  double cap = 0;
  for (const auto& tr : r.mesh.triangles) {
    const Eigen::Vector3d a = r.mesh.vertices[size_t(tr[0])], b = r.mesh.vertices[size_t(tr[1])],
                          c = r.mesh.vertices[size_t(tr[2])];
    EXPECT_GE(std::min({a.z(), b.z(), c.z()}), r.plane_z) << what << ": a point below the plane";
    if (a.z() == r.plane_z && b.z() == r.plane_z && c.z() == r.plane_z) {
      const Eigen::Vector3d n = (b - a).cross(c - a);
      EXPECT_LT(n.z(), 0) << what << ": cap triangle facing up";
      cap += -0.5 * n.z();
    }
  }
  return cap;
}

TEST(BaseCut, BoxWithThroughHoleCapsBothLoopsExactly) {
  // 6 x 6 voxels with a 2 x 2 hole through it, 5 layers, 2 mm voxels.
  const TriMesh m = voxelPrism({"######", "######", "##..##", "##..##", "######", "######"}, 5, 2.0);
  ASSERT_TRUE(analyzeTopology(m).closed());
  for (double depth : {0.7, 2.0, 4.0 + 1e-9, 9.3}) {  // through faces and on vertex layers
    BaseCutOptions o;
    o.depth_mm = depth;
    const BaseCutResult r = cutBase(m, o);
    const std::string what = "depth " + std::to_string(depth);
    const double cap = checkCut(r, what);
    EXPECT_EQ(r.cap_loops, 2u) << what;
    EXPECT_EQ(r.cap_holes, 1u) << what;
    const double area = 12.0 * 12.0 - 4.0 * 4.0;  // analytic section
    EXPECT_NEAR(cap, area, 1e-9 * area) << what;
    EXPECT_NEAR(r.cap_area_mm2, area, 1e-9 * area) << what;
    const double volume = area * (10.0 - depth);
    EXPECT_NEAR(meshMoments(r.mesh).v, volume, 1e-6 * volume) << what;
    EXPECT_NEAR(r.removed_volume_mm3, area * depth, 1e-6 * area * 10.0) << what;
    EXPECT_DOUBLE_EQ(r.plane_z, depth);
  }
}

TEST(BaseCut, TwoIslandsAndANotchedSection) {
  // Two separate parts (one U-shaped: a non-convex section with collinear runs).
  const TriMesh m = voxelPrism({"###..#", "#.#..#", "#.#..#", "###..#"}, 3, 1.5);
  BaseCutOptions o;
  o.depth_mm = 1.1;
  const BaseCutResult r = cutBase(m, o);
  const double cap = checkCut(r, "islands");
  const double area = (10 + 4) * 1.5 * 1.5;  // ring 3 x 4 less 1 x 2, bar 1 x 4
  EXPECT_EQ(r.cap_loops, 3u);  // the ring's two loops and the bar
  EXPECT_EQ(r.cap_holes, 1u);
  EXPECT_NEAR(cap, area, 1e-9 * area);
  EXPECT_NEAR(meshMoments(r.mesh).v, area * (4.5 - 1.1), 1e-6 * area * 4.5);
}

// A box rotated about x (its section is a slanted rectangle, the cut goes through the side
// faces at an angle): the volume above the plane is Lx times the area of the rotated
// rectangle above the line z = plane, computed by clipping that 2D polygon independently.
TEST(BaseCut, RotatedBoxVolumeMatchesTheAnalyticClippedPrism) {
  const double lx = 7.0, ly = 5.0, lz = 3.0, angle = 0.4;
  TriMesh m = voxelPrism({"#"}, 1, 1.0);  // unit cube, 12 triangles
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
  for (auto& v : m.vertices) v = rot * Eigen::Vector3d(v.x() * lx, v.y() * ly, v.z() * lz);
  // The rotated rectangle in the (y, z) plane.
  std::vector<Eigen::Vector2d> rect;
  for (auto c : {Eigen::Vector2d(0, 0), Eigen::Vector2d(ly, 0), Eigen::Vector2d(ly, lz),
                 Eigen::Vector2d(0, lz)})
    rect.emplace_back(std::cos(angle) * c.x() - std::sin(angle) * c.y(),
                      std::sin(angle) * c.x() + std::cos(angle) * c.y());
  double zmin = 1e300;
  for (auto& p : rect) zmin = std::min(zmin, p.y());
  for (double depth : {0.3, 1.7, 3.9}) {
    const double zp = zmin + depth;
    // Sutherland-Hodgman of the rectangle against z >= zp, then the shoelace area.
    std::vector<Eigen::Vector2d> poly;
    for (size_t i = 0; i < 4; ++i) {
      const auto& a = rect[i];
      const auto& b = rect[(i + 1) % 4];
      if (a.y() >= zp) poly.push_back(a);
      if ((a.y() - zp) * (b.y() - zp) < 0)
        poly.push_back(a + (zp - a.y()) / (b.y() - a.y()) * (b - a));
    }
    double area = 0;
    for (size_t i = 0; i < poly.size(); ++i)
      area += poly[i].x() * poly[(i + 1) % poly.size()].y() -
              poly[(i + 1) % poly.size()].x() * poly[i].y();
    const double volume = lx * 0.5 * area;
    BaseCutOptions o;
    o.depth_mm = depth;
    const BaseCutResult r = cutBase(m, o);
    checkCut(r, "rotated " + std::to_string(depth));
    EXPECT_NEAR(meshMoments(r.mesh).v, volume, 1e-6 * volume) << depth;
    EXPECT_EQ(r.cap_loops, 1u);
  }
}

TEST(BaseCut, TriangulatePolygonUsesEveryVertexWithCollinearRuns) {
  // A square with 3 points on every side and a square hole with collinear points.
  std::vector<Eigen::Vector2d> outer, hole;
  for (int i = 0; i < 4; ++i) outer.emplace_back(i, 0);
  for (int i = 0; i < 4; ++i) outer.emplace_back(4, i);
  for (int i = 0; i < 4; ++i) outer.emplace_back(4 - i, 4);
  for (int i = 0; i < 4; ++i) outer.emplace_back(0, 4 - i);
  for (double t : {1.0, 2.0, 3.0}) hole.emplace_back(1, 4 - t);  // clockwise: down the left,
  hole.emplace_back(2, 1);
  hole.emplace_back(3, 1);
  hole.emplace_back(3, 2);
  hole.emplace_back(3, 3);
  hole.emplace_back(2, 3);
  // (1,3) (1,2) (1,1) (2,1) (3,1) (3,2) (3,3) (2,3): that is counter-clockwise; reverse it.
  std::reverse(hole.begin(), hole.end());
  const auto tris = triangulatePolygon({outer, hole});
  std::vector<Eigen::Vector2d> all = outer;
  all.insert(all.end(), hole.begin(), hole.end());
  double area = 0;
  std::set<std::pair<int32_t, int32_t>> edges;
  for (const auto& t : tris) {
    const auto &a = all[size_t(t[0])], &b = all[size_t(t[1])], &c = all[size_t(t[2])];
    const double A = 0.5 * ((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
    EXPECT_GT(A, 0);
    area += A;
    for (int k = 0; k < 3; ++k) edges.insert({t[size_t(k)], t[size_t((k + 1) % 3)]});
  }
  EXPECT_NEAR(area, 16.0 - 4.0, 1e-12);
  EXPECT_EQ(tris.size(), outer.size() + hole.size());  // n + 2h - 2 for one hole: 16 + 8
  // Every loop edge is used in its own direction by exactly one triangle.
  for (size_t i = 0; i < outer.size(); ++i)
    EXPECT_TRUE(edges.count({int32_t(i), int32_t((i + 1) % outer.size())})) << i;
  const int32_t h0 = int32_t(outer.size());
  for (size_t i = 0; i < hole.size(); ++i)
    EXPECT_TRUE(edges.count({h0 + int32_t(i), h0 + int32_t((i + 1) % hole.size())})) << i;
}

TEST(BaseCut, BadDepths) {
  const TriMesh m = voxelPrism({"#"}, 1, 1.0);
  BaseCutOptions o;
  o.depth_mm = -1;
  try {
    cutBase(m, o);
    ADD_FAILURE() << "a negative depth is accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadOptions) << e.what();
  }
  o.depth_mm = 1.0;  // the whole model: nothing left (the base-cut search relies on the code)
  try {
    cutBase(m, o);
    ADD_FAILURE() << "a cut of the whole model is accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNothingToCarve) << e.what();
  }
  o.depth_mm = 0.0;
  EXPECT_EQ(cutBase(m, o).mesh.triangles.size(), m.triangles.size());
}

}  // namespace
}  // namespace sfcarve
