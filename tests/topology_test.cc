#include "sfcarve/geometry/topology.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

namespace sfcarve {
namespace {

// Axis-aligned box [lo, lo + size]^3 with outward (CCW from outside) triangles, indexed.
TriMesh box(const Eigen::Vector3d& lo, double size) {
  TriMesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.push_back(lo + size * Eigen::Vector3d(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  }
  // Each face as a quad a b c d, CCW seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// Every triangle with its own three vertices (like an STL file).
TriMesh soup(const TriMesh& m) {
  TriMesh s;
  for (const auto& t : m.triangles) {
    const int32_t b = static_cast<int32_t>(s.vertices.size());
    for (int k = 0; k < 3; ++k) s.vertices.push_back(m.vertices[t[k]]);
    s.triangles.push_back({b, b + 1, b + 2});
  }
  return s;
}

TEST(Topology, ClosedCube) {
  const TriMesh m = box({0, 0, 0}, 10.0);
  const MeshTopology t = analyzeTopology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.oriented());
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.nonmanifold_edges, 0u);
  EXPECT_EQ(t.misoriented_edges, 0u);
  EXPECT_EQ(t.degenerate_triangles, 0u);
  ASSERT_EQ(t.shells.size(), 1u);
  EXPECT_EQ(t.shells[0].triangles.size(), 12u);
  EXPECT_NEAR(t.shells[0].signed_volume_mm3, 1000.0, 1e-9);
  EXPECT_FALSE(t.shells[0].is_void);
  EXPECT_EQ(t.voidShells(), 0u);
}

TEST(Topology, EmptyMesh) {
  const MeshTopology t = analyzeTopology(TriMesh{});
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.shells.empty());
}

TEST(Topology, OpenCubeHasBoundaryEdges) {
  TriMesh m = box({0, 0, 0}, 10.0);
  m.triangles.pop_back();  // remove one triangle: its three edges become boundary edges
  const MeshTopology t = analyzeTopology(m);
  EXPECT_FALSE(t.closed());
  EXPECT_EQ(t.boundary_edges, 3u);
  EXPECT_TRUE(t.oriented());
}

TEST(Topology, FlippedTriangleIsMisoriented) {
  TriMesh m = box({0, 0, 0}, 10.0);
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  const MeshTopology t = analyzeTopology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_FALSE(t.oriented());
  EXPECT_EQ(t.misoriented_edges, 3u);
}

TEST(Topology, NonManifoldEdge) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};  // edge 0-1 used three times
  const MeshTopology t = analyzeTopology(m);
  EXPECT_EQ(t.nonmanifold_edges, 1u);
  EXPECT_EQ(t.boundary_edges, 6u);
  EXPECT_FALSE(t.closed());
  ASSERT_EQ(t.shells.size(), 1u);
  EXPECT_EQ(t.shells[0].triangles.size(), 3u);
}

TEST(Topology, DegenerateTriangles) {
  TriMesh m = box({0, 0, 0}, 10.0);
  m.vertices.push_back({5, 0, 0});   // 8: on edge 0-1 (collinear)
  m.triangles.push_back({0, 0, 1});  // repeated index
  m.triangles.push_back({0, 8, 1});  // zero area, distinct indices
  const MeshTopology t = analyzeTopology(m);
  EXPECT_EQ(t.degenerate_triangles, 2u);
}

TEST(Topology, ShellsAndVoids) {
  TriMesh m = box({0, 0, 0}, 10.0);
  m.append(box({3, 3, 3}, 2.0), /*flip=*/true);  // inner void, reversed
  m.append(box({20, 0, 0}, 1.0));                // a separate solid
  const MeshTopology t = analyzeTopology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.oriented());
  ASSERT_EQ(t.shells.size(), 3u);
  EXPECT_EQ(t.shells[0].triangles.front(), 0);
  EXPECT_EQ(t.shells[1].triangles.front(), 12);
  EXPECT_EQ(t.shells[2].triangles.front(), 24);
  EXPECT_NEAR(t.shells[0].signed_volume_mm3, 1000.0, 1e-9);
  EXPECT_NEAR(t.shells[1].signed_volume_mm3, -8.0, 1e-9);
  EXPECT_NEAR(t.shells[2].signed_volume_mm3, 1.0, 1e-9);
  EXPECT_FALSE(t.shells[0].is_void);
  EXPECT_TRUE(t.shells[1].is_void);
  EXPECT_EQ(t.voidShells(), 1u);
}

TEST(Topology, SoupIsOpenUntilWelded) {
  const TriMesh s = soup(box({0, 0, 0}, 10.0));
  EXPECT_EQ(s.vertices.size(), 36u);
  EXPECT_EQ(analyzeTopology(s).boundary_edges, 36u);
  const TriMesh w = weldVertices(s);
  EXPECT_EQ(w.vertices.size(), 8u);
  EXPECT_EQ(w.triangles.size(), 12u);
  const MeshTopology t = analyzeTopology(w);
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.oriented());
  ASSERT_EQ(t.shells.size(), 1u);
  EXPECT_NEAR(t.shells[0].signed_volume_mm3, 1000.0, 1e-9);
  // First-occurrence order: the first triangle's vertices come first.
  EXPECT_EQ(w.vertices[0], s.vertices[0]);
  EXPECT_EQ(w.vertices[1], s.vertices[1]);
  EXPECT_EQ(w.vertices[2], s.vertices[2]);
}

TEST(Topology, WeldNegativeZero) {
  TriMesh m;
  m.vertices = {{0.0, 0, 0}, {-0.0, 0, 0}, {1, 0, 0}};
  m.triangles = {{0, 1, 2}};
  const TriMesh w = weldVertices(m);
  EXPECT_EQ(w.vertices.size(), 2u);
  EXPECT_TRUE(w.triangles.empty());  // collapsed triangle dropped
}

TEST(Topology, WeldWithTolerance) {
  TriMesh s = soup(box({0, 0, 0}, 10.0));
  // Perturb every copy a little (< 1e-4 mm); exact welding then fails, tolerant welding works.
  for (size_t i = 0; i < s.vertices.size(); ++i) {
    s.vertices[i] +=
        1e-5 * Eigen::Vector3d(std::sin(i * 1.0), std::cos(i * 2.0), std::sin(i * 3.0));
  }
  EXPECT_GT(weldVertices(s).vertices.size(), 8u);
  const TriMesh w = weldVertices(s, 1e-3);
  EXPECT_EQ(w.vertices.size(), 8u);
  EXPECT_EQ(w.triangles.size(), 12u);
  EXPECT_TRUE(analyzeTopology(w).closed());
  // A tolerance larger than the box collapses everything.
  EXPECT_TRUE(weldVertices(s, 100.0).triangles.empty());
}

// A closed, oriented torus-shaped grid surface with ~1M triangles: counts must stay exact.
TEST(Topology, LargeTorus) {
  const int nu = 1000, nv = 500;
  TriMesh m;
  m.vertices.reserve(nu * nv);
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const double u = 2 * M_PI * i / nu, v = 2 * M_PI * j / nv;
      m.vertices.push_back({(30 + 10 * std::cos(v)) * std::cos(u),
                            (30 + 10 * std::cos(v)) * std::sin(u), 10 * std::sin(v)});
    }
  }
  auto id = [&](int i, int j) { return ((i % nu) * nv) + (j % nv); };
  for (int i = 0; i < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    }
  }
  const MeshTopology t = analyzeTopology(m);
  EXPECT_TRUE(t.closed());
  EXPECT_TRUE(t.oriented());
  ASSERT_EQ(t.shells.size(), 1u);
  EXPECT_EQ(t.shells[0].triangles.size(), m.triangles.size());
  // Torus volume 2 pi^2 R r^2, approximated by the polyhedron within 0.1%.
  const double exact = 2 * M_PI * M_PI * 30 * 100;
  EXPECT_NEAR(std::abs(t.shells[0].signed_volume_mm3), exact, 1e-3 * exact);
}

}  // namespace
}  // namespace sfcarve
