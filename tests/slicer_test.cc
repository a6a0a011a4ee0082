// Tests of the mesh slicer on boxes and prisms whose slices are known: which pixel centres lie
// inside is decided here independently, by point-in-rectangle / point-in-polygon tests.
#include "sfcarve/check/slicer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <utility>
#include <vector>

#include "test_meshes.h"
#include "test_rasters.h"

namespace sfcarve {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using testing::makeBox;
using testing::Mask;
using testing::toMask;

PixelGrid grid(double x0, double y0, double pixel, int width, int height) {
  PixelGrid g;
  g.x0_mm = x0;
  g.y0_mm = y0;
  g.pixel_mm = pixel;
  g.width = width;
  g.height = height;
  return g;
}

double signedVolume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  return v;
}

struct Slice {
  Mask material, envelope;
};

Slice sliceLayer(const TriMesh& m, const std::vector<uint8_t>& outer, const PixelGrid& g,
                 double z_min, double layer, int layers, int n) {
  const MeshSlicer slicer(m, outer, g, z_min, layer, layers);
  SpanRaster mat, env;
  SliceScratch sc;
  slicer.slice(n, &mat, &env, &sc);
  EXPECT_EQ(mat.rows(), g.height);
  EXPECT_EQ(env.rows(), g.height);
  return {toMask(mat, g.width), toMask(env, g.width)};
}

// The pixels whose centres lie in [x0, x1) x [y0, y1).
Mask rect(const PixelGrid& g, double x0, double x1, double y0, double y1) {
  return testing::makeMask(g.width, g.height, [&](int i, int j) {
    const double x = g.x0_mm + (i + 0.5) * g.pixel_mm, y = g.y0_mm + (j + 0.5) * g.pixel_mm;
    return x >= x0 && x < x1 && y >= y0 && y < y1;
  });
}

// Pixel-wise a op b.
template <typename Op>
Mask combine(Mask a, const Mask& b, Op op) {
  for (size_t j = 0; j < a.size(); ++j)
    for (size_t i = 0; i < a[j].size(); ++i) a[j][i] = op(a[j][i] != 0, b[j][i] != 0) ? 1 : 0;
  return a;
}
Mask operator-(const Mask& a, const Mask& b) {
  return combine(a, b, [](bool p, bool q) { return p && !q; });
}
Mask operator|(const Mask& a, const Mask& b) {
  return combine(a, b, [](bool p, bool q) { return p || q; });
}
Mask operator^(const Mask& a, const Mask& b) {
  return combine(a, b, [](bool p, bool q) { return p != q; });
}

TEST(PixelGrid, ColumnIsTheFirstCentreAtOrRightOfX) {
  const PixelGrid g = grid(-1.0, 2.0, 0.5, 10, 4);  // centres x = -0.75, -0.25, ..., 3.75
  EXPECT_EQ(g.column(-0.75), 0);
  EXPECT_EQ(g.column(-0.7), 1);
  EXPECT_EQ(g.column(0.25), 2);
  EXPECT_EQ(g.column(0.26), 3);
  EXPECT_EQ(g.column(-100.0), 0);
  EXPECT_EQ(g.column(3.75), 9);
  EXPECT_EQ(g.column(3.76), 10);
  EXPECT_EQ(g.column(100.0), 10);
  EXPECT_DOUBLE_EQ(g.yc(0), 2.25);
  EXPECT_DOUBLE_EQ(g.yc(3), 3.75);
}

TEST(MeshSlicer, LayerHeightsAreLayerCentres) {
  const TriMesh m = makeBox(Vector3d(0, 0, 0.3), Vector3d(1, 1, 1.3));
  const std::vector<uint8_t> outer(m.triangles.size(), 1);
  const MeshSlicer s(m, outer, grid(0, 0, 1, 1, 1), 0.3, 0.25, 4);
  EXPECT_EQ(s.layers(), 4);
  EXPECT_DOUBLE_EQ(s.z(0), 0.425);
  EXPECT_DOUBLE_EQ(s.z(3), 0.3 + 3.5 * 0.25);
}

TEST(MeshSlicer, BoxSliceIsTheCentresInsideTheRectangle) {
  const PixelGrid g = grid(0, 0, 1, 8, 8);
  const TriMesh m = makeBox(Vector3d(1.2, 2.3, 0), Vector3d(4.2, 5.3, 1));
  const std::vector<uint8_t> outer(m.triangles.size(), 1);
  const Slice s = sliceLayer(m, outer, g, 0.0, 1.0, 1, 0);
  const Mask want = rect(g, 1.2, 4.2, 2.3, 5.3);
  EXPECT_EQ(testing::count(want), 9);  // columns 1..3, rows 2..4
  EXPECT_EQ(s.material, want);
  EXPECT_EQ(s.envelope, want);
}

// Pixel centres exactly on the slice boundary: inside on the left and bottom edges, outside
// on the right and top edges.
TEST(MeshSlicer, CentresOnTheBoundaryFollowTheHalfOpenRule) {
  const PixelGrid g = grid(0, 0, 1, 8, 8);
  const TriMesh m = makeBox(Vector3d(1.5, 2.5, 0), Vector3d(4.5, 5.5, 1));
  const Slice s = sliceLayer(m, std::vector<uint8_t>(m.triangles.size(), 1), g, 0.0, 1.0, 1, 0);
  const Mask want = rect(g, 1.5, 4.5, 2.5, 5.5);  // columns 1..3 (centres 1.5..3.5), rows 2..4
  EXPECT_EQ(testing::count(want), 9);
  EXPECT_EQ(s.material, want);
}

TEST(MeshSlicer, VoidShellIsAHoleInTheMaterialButNotInTheEnvelope) {
  const PixelGrid g = grid(0, 0, 1, 10, 10);
  TriMesh m = makeBox(Vector3d(0, 0, 0), Vector3d(10, 10, 2));
  std::vector<uint8_t> outer(m.triangles.size(), 1);
  m.append(makeBox(Vector3d(3.2, 3.2, 0.5), Vector3d(6.8, 6.8, 1.5)), /*flip=*/true);
  outer.resize(m.triangles.size(), 0);
  const Slice s = sliceLayer(m, outer, g, 0.0, 2.0, 1, 0);  // z = 1
  const Mask full = rect(g, 0, 10, 0, 10), hole = rect(g, 3.2, 6.8, 3.2, 6.8);
  EXPECT_EQ(testing::count(hole), 16);
  EXPECT_EQ(s.material, full - hole);
  EXPECT_EQ(s.envelope, full);
}

// Overlapping solids: even-odd material is their symmetric difference, the envelope their
// union.
TEST(MeshSlicer, OverlappingSolidsEvenOddVersusUnion) {
  const PixelGrid g = grid(0, 0, 1, 10, 4);
  TriMesh m = makeBox(Vector3d(0.2, 0.2, 0), Vector3d(5.2, 3.2, 1));
  m.append(makeBox(Vector3d(3.2, 0.2, 0), Vector3d(8.2, 3.2, 1)));
  const Slice s = sliceLayer(m, std::vector<uint8_t>(m.triangles.size(), 1), g, 0.0, 1.0, 1, 0);
  const Mask a = rect(g, 0.2, 5.2, 0.2, 3.2), b = rect(g, 3.2, 8.2, 0.2, 3.2);
  EXPECT_EQ(testing::count(a ^ b), 18);  // columns 0..2 and 5..7 of rows 0..2
  EXPECT_EQ(s.material, a ^ b);
  EXPECT_EQ(s.envelope, a | b);
}

// A triangle is cut by the plane z only when some vertex lies strictly above z.
TEST(MeshSlicer, TopExactlyAtTheLayerHeightIsNotCut) {
  const PixelGrid g = grid(0, 0, 1, 4, 4);
  const std::vector<uint8_t> outer(12, 1);
  const TriMesh flush = makeBox(Vector3d(0.2, 0.2, 0), Vector3d(3.2, 3.2, 0.75));
  EXPECT_EQ(testing::count(sliceLayer(flush, outer, g, 0.0, 0.5, 2, 0).material), 9);
  EXPECT_EQ(testing::count(sliceLayer(flush, outer, g, 0.0, 0.5, 2, 1).material), 0);
  const TriMesh above = makeBox(Vector3d(0.2, 0.2, 0), Vector3d(3.2, 3.2, 0.75 + 1e-9));
  EXPECT_EQ(testing::count(sliceLayer(above, outer, g, 0.0, 0.5, 2, 1).material), 9);
}

// A frustum of a regular n-gon prism: the slice at height z is the regular n-gon of radius
// r(z) interpolated between the bottom and top radii.
TriMesh frustum(int n, double r0, double r1, double h, const Vector2d& c, double phase) {
  TriMesh m;
  m.vertices.push_back({c.x(), c.y(), 0.0});
  m.vertices.push_back({c.x(), c.y(), h});
  for (int ring = 0; ring < 2; ++ring)
    for (int k = 0; k < n; ++k) {
      const double a = phase + 2.0 * M_PI * k / n, r = ring ? r1 : r0;
      m.vertices.push_back({c.x() + r * std::cos(a), c.y() + r * std::sin(a), ring ? h : 0.0});
    }
  auto b = [&](int k) { return 2 + k % n; };
  auto t = [&](int k) { return 2 + n + k % n; };
  for (int k = 0; k < n; ++k) {
    m.triangles.push_back({0, b(k + 1), b(k)});
    m.triangles.push_back({1, t(k), t(k + 1)});
    m.triangles.push_back({b(k), b(k + 1), t(k + 1)});
    m.triangles.push_back({b(k), t(k + 1), t(k)});
  }
  if (signedVolume(m) < 0)
    for (auto& tri : m.triangles) std::swap(tri[1], tri[2]);
  return m;
}

TEST(MeshSlicer, FrustumSlicesMatchPointInPolygon) {
  const int n = 64;
  const Vector2d c(0.123, -0.071);
  const double phase = 0.3, r0 = 10.0, r1 = 5.0, h = 10.0;
  const TriMesh m = frustum(n, r0, r1, h, c, phase);
  const PixelGrid g = grid(-10.5, -10.5, 0.1, 210, 210);
  const std::vector<uint8_t> outer(m.triangles.size(), 1);
  const MeshSlicer slicer(m, outer, g, 0.0, 2.0, 5);
  SpanRaster mat, env;
  SliceScratch sc;
  for (int layer = 0; layer < 5; ++layer) {
    slicer.slice(layer, &mat, &env, &sc);
    const Mask got = toMask(mat, g.width);
    EXPECT_EQ(got, toMask(env, g.width));
    const double z = 1.0 + 2.0 * layer, r = r0 + (r1 - r0) * z / h;
    int64_t checked = 0;
    for (int j = 0; j < g.height; ++j)
      for (int i = 0; i < g.width; ++i) {
        const Vector2d q(g.x0_mm + (i + 0.5) * g.pixel_mm, g.y0_mm + (j + 0.5) * g.pixel_mm);
        // Signed distance to the nearest edge line of the convex n-gon, > 0 inside.
        double d = 1e300;
        for (int k = 0; k < n; ++k) {
          const double a0 = phase + 2.0 * M_PI * k / n, a1 = phase + 2.0 * M_PI * (k + 1) / n;
          const Vector2d p0 = c + r * Vector2d(std::cos(a0), std::sin(a0));
          const Vector2d p1 = c + r * Vector2d(std::cos(a1), std::sin(a1));
          const Vector2d e = (p1 - p0).normalized();
          d = std::min(d, e.x() * (q.y() - p0.y()) - e.y() * (q.x() - p0.x()));
        }
        if (std::abs(d) < 1e-9) continue;  // too close to call
        ++checked;
        EXPECT_EQ(got[j][i] != 0, d > 0) << "layer " << layer << " pixel " << i << " " << j;
      }
    EXPECT_GT(checked, 210 * 210 - 10);
    const double area = 0.5 * n * r * r * std::sin(2.0 * M_PI / n);
    EXPECT_NEAR(double(testing::count(got)) * 0.01, area, 2.0 * n * r * std::sin(M_PI / n) * 0.1);
  }
}

}  // namespace
}  // namespace sfcarve
