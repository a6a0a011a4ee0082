// Mass properties and ground contact of meshes (body.h) against values computed by hand:
// boxes and a corner tetrahedron (closed-form integrals), squares, triangles and an L-shaped
// polygon (areas and centroids by decomposition).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "sfcarve/geometry/body.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

using testing::makeBox;

// The corner tetrahedron with vertices 0, a e_x, b e_y, c e_z, outward oriented.
TriMesh cornerTetra(double a, double b, double c) {
  TriMesh m;
  m.vertices = {{0, 0, 0}, {a, 0, 0}, {0, b, 0}, {0, 0, c}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

TEST(MeshMoments, BoxVolumeCentroidAndInertia) {
  // Box [1,3] x [2,5] x [0,4]: sides 2, 3, 4.
  const Moments m = meshMoments(makeBox({1, 2, 0}, {3, 5, 4}));
  EXPECT_NEAR(m.v, 24.0, 1e-12);
  EXPECT_NEAR((m.centreOfMass() - Eigen::Vector3d(2.0, 3.5, 2.0)).norm(), 0.0, 1e-12);
  // int x^2 dV = (3*4) * (3^3 - 1^3) / 3 = 104; int xy dV = 4 * (9-1)/2 * (25-4)/2 = 168.
  EXPECT_NEAR(m.pp(0, 0), 104.0, 1e-10);
  EXPECT_NEAR(m.pp(0, 1), 168.0, 1e-10);
  EXPECT_NEAR(m.pp(1, 0), 168.0, 1e-10);
  // Inertia about the centre of mass, unit density: I_xx = V (b^2 + c^2) / 12, etc.
  const Eigen::Matrix3d inertia = m.inertia();
  EXPECT_NEAR(inertia(0, 0), 24.0 * (9 + 16) / 12, 1e-10);
  EXPECT_NEAR(inertia(1, 1), 24.0 * (4 + 16) / 12, 1e-10);
  EXPECT_NEAR(inertia(2, 2), 24.0 * (4 + 9) / 12, 1e-10);
  EXPECT_NEAR(inertia(0, 1), 0.0, 1e-10);
  EXPECT_NEAR(inertia(0, 2), 0.0, 1e-10);
  EXPECT_NEAR(inertia(1, 2), 0.0, 1e-10);
}

TEST(MeshMoments, CornerTetrahedronClosedForm) {
  const double a = 2, b = 3, c = 5;
  const Moments m = meshMoments(cornerTetra(a, b, c));
  const double v = a * b * c / 6;
  EXPECT_NEAR(m.v, v, 1e-12);
  EXPECT_NEAR((m.centreOfMass() - Eigen::Vector3d(a / 4, b / 4, c / 4)).norm(), 0.0, 1e-12);
  // int x^2 dV = a^3 b c / 60, int x y dV = a^2 b^2 c / 120 (and permutations).
  EXPECT_NEAR(m.pp(0, 0), a * a * a * b * c / 60, 1e-10);
  EXPECT_NEAR(m.pp(1, 1), a * b * b * b * c / 60, 1e-10);
  EXPECT_NEAR(m.pp(2, 2), a * b * c * c * c / 60, 1e-10);
  EXPECT_NEAR(m.pp(0, 1), a * a * b * b * c / 120, 1e-10);
  EXPECT_NEAR(m.pp(1, 2), a * b * b * c * c / 120, 1e-10);
  EXPECT_NEAR(m.pp(0, 2), a * a * b * c * c / 120, 1e-10);
}

TEST(MeshMoments, InwardShellSubtractsAndFarOffsetKeepsPrecision) {
  // A 10 mm cube with a reversed (inward-facing) 4 mm cube inside: a hollow cube, far from the
  // origin. Volume 1000 - 64; centre of mass moves away from the hole.
  const Eigen::Vector3d o(1e4, -2e4, 5e3);
  TriMesh m = makeBox(o, o + Eigen::Vector3d(10, 10, 10));
  m.append(makeBox(o + Eigen::Vector3d(1, 1, 1), o + Eigen::Vector3d(5, 5, 5)), /*flip=*/true);
  const Moments mm = meshMoments(m);
  EXPECT_NEAR(mm.v, 936.0, 1e-8);
  // com = (1000 * 5 - 64 * 3) / 936 along each axis, relative to o.
  const double c = (1000.0 * 5 - 64.0 * 3) / 936.0;
  EXPECT_NEAR((mm.centreOfMass() - o - Eigen::Vector3d(c, c, c)).norm(), 0.0, 1e-8);
  // An inside-out mesh has negative volume.
  TriMesh flipped;
  flipped.append(makeBox({0, 0, 0}, {1, 2, 3}), true);
  EXPECT_NEAR(meshMoments(flipped).v, -6.0, 1e-12);
  EXPECT_EQ(meshMoments(TriMesh{}).v, 0.0);
}

TEST(Principal, MomentsAscendingAndAxesOfARotatedBox) {
  // Box 2 x 3 x 4 (inertia diag(50, 40, 26)) rotated by R: the principal moments are
  // 26, 40, 50 and the axes R e_z, R e_y, R e_x (up to sign).
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  TriMesh box = makeBox({-1, -1.5, -2}, {1, 1.5, 2});
  for (auto& v : box.vertices) v = R * v;
  const Principal p = principal(meshMoments(box).inertia());
  EXPECT_NEAR(p.moments[0], 26.0, 1e-9);
  EXPECT_NEAR(p.moments[1], 40.0, 1e-9);
  EXPECT_NEAR(p.moments[2], 50.0, 1e-9);
  EXPECT_NEAR(std::abs(p.axes.col(0).dot(R.col(2))), 1.0, 1e-9);
  EXPECT_NEAR(std::abs(p.axes.col(1).dot(R.col(1))), 1.0, 1e-9);
  EXPECT_NEAR(std::abs(p.axes.col(2).dot(R.col(0))), 1.0, 1e-9);
}

double signedArea(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const auto& u = p[i];
    const auto& w = p[(i + 1) % p.size()];
    a += u.x() * w.y() - w.x() * u.y();
  }
  return 0.5 * a;
}

TEST(ConvexHull, DropsInteriorCollinearAndDuplicatePoints) {
  // Square [0,2]^2 corners, its centre, a point on an edge (collinear) and a duplicate corner.
  const std::vector<Eigen::Vector2d> pts = {{2, 2}, {0, 0}, {1, 1}, {2, 0}, {1, 0},
                                            {0, 2}, {2, 2}, {0, 1e-3}};
  const auto h = convexHull(pts);
  ASSERT_EQ(h.size(), 4u);
  EXPECT_NEAR(signedArea(h), 4.0, 1e-12) << "hull must be counter-clockwise";
  for (const Eigen::Vector2d& corner : {Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 0),
                                        Eigen::Vector2d(2, 2), Eigen::Vector2d(0, 2)}) {
    bool found = false;
    for (const auto& q : h) found |= q == corner;
    EXPECT_TRUE(found) << corner.transpose();
  }
  // Fewer than three distinct points come back as they are (sorted, unique).
  EXPECT_EQ(convexHull({{1, 1}, {1, 1}}).size(), 1u);
  EXPECT_EQ(convexHull({{3, 1}, {1, 1}}).size(), 2u);
  EXPECT_TRUE(convexHull({}).empty());
}

TEST(SignedMargin, SquareInsideOutsideAndDegenerateHulls) {
  const std::vector<Eigen::Vector2d> sq = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  EXPECT_NEAR(signedMargin(sq, {1, 1}), 1.0, 1e-12);
  EXPECT_NEAR(signedMargin(sq, {0.5, 1.2}), 0.5, 1e-12);
  EXPECT_NEAR(signedMargin(sq, {2, 1}), 0.0, 1e-12);
  EXPECT_NEAR(signedMargin(sq, {3, 1}), -1.0, 1e-12);
  EXPECT_NEAR(signedMargin(sq, {3, 3}), -std::sqrt(2.0), 1e-12);
  // One point: minus the distance to it. A segment: minus the distance to the segment.
  EXPECT_NEAR(signedMargin({{1, 1}}, {4, 5}), -5.0, 1e-12);
  EXPECT_NEAR(signedMargin({{0, 0}, {4, 0}}, {2, 3}), -3.0, 1e-12);
  EXPECT_NEAR(signedMargin({{0, 0}, {4, 0}}, {7, 4}), -5.0, 1e-12);
  EXPECT_EQ(signedMargin({}, {0, 0}), -std::numeric_limits<double>::infinity());
}

TEST(PolygonCentroid, TriangleAndLShape) {
  double area = 0;
  const Eigen::Vector2d t = polygonCentroid({{0, 0}, {3, 0}, {0, 3}}, &area);
  EXPECT_NEAR(area, 4.5, 1e-12);
  EXPECT_NEAR((t - Eigen::Vector2d(1, 1)).norm(), 0.0, 1e-12);
  // L = [0,2]x[0,1] (area 2, centroid (1, 0.5)) + [0,1]x[1,2] (area 1, centroid (0.5, 1.5)).
  const Eigen::Vector2d l = polygonCentroid({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}}, &area);
  EXPECT_NEAR(area, 3.0, 1e-12);
  EXPECT_NEAR((l - Eigen::Vector2d(2.5 / 3, 2.5 / 3)).norm(), 0.0, 1e-12);
  // Fewer than three points: the mean.
  EXPECT_NEAR((polygonCentroid({{0, 0}, {4, 2}}) - Eigen::Vector2d(2, 1)).norm(), 0.0, 1e-12);
}

TEST(ContactRegion, FlatBottomOfABox) {
  const ContactRegion cr = contactRegion(makeBox({0, 0, 1}, {4, 2, 5}));
  EXPECT_EQ(cr.ground_z, 1.0);
  EXPECT_EQ(cr.hull.size(), 4u);
  EXPECT_NEAR(cr.area_mm2, 8.0, 1e-12);
  EXPECT_NEAR((cr.centroid - Eigen::Vector2d(2, 1)).norm(), 0.0, 1e-12);
  EXPECT_FALSE(cr.pointed());
}

TEST(ContactRegion, TwoFeetSpanTheirHull) {
  // Two 1 mm feet under a bar: the support polygon is the hull of both, [0,4] x [0,1]; the
  // centre is the area centroid of the two (equal) contact faces.
  TriMesh m = makeBox({0, 0, 0}, {1, 1, 1});
  m.append(makeBox({3, 0, 0}, {4, 1, 1}));
  m.append(makeBox({0, 0, 1}, {4, 1, 2}));
  const ContactRegion cr = contactRegion(m);
  EXPECT_NEAR(cr.area_mm2, 4.0, 1e-12);
  EXPECT_NEAR((cr.centroid - Eigen::Vector2d(2, 0.5)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(signedMargin(cr.hull, {2, 0.5}), 0.5, 1e-12);
}

TEST(ContactRegion, EpsilonBandDecidesWhichVerticesTouch) {
  // Box [0,4] x [0,2] x [0,3] with the bottom corner at (0,0) raised by 0.05 mm.
  TriMesh m = makeBox({0, 0, 0}, {4, 2, 3});
  m.vertices[0].z() = 0.05;
  const ContactRegion wide = contactRegion(m, ContactOptions{0.1});
  EXPECT_EQ(wide.hull.size(), 4u);
  EXPECT_NEAR(wide.area_mm2, 8.0, 1e-12);
  // With a 0.01 mm band the raised corner does not touch: the hull is the triangle
  // (4,0), (4,2), (0,2); no bottom triangle lies in the band, so the centre is the hull's.
  const ContactRegion narrow = contactRegion(m, ContactOptions{0.01});
  EXPECT_EQ(narrow.hull.size(), 3u);
  EXPECT_NEAR(narrow.area_mm2, 4.0, 1e-12);
  EXPECT_NEAR((narrow.centroid - Eigen::Vector2d(8.0 / 3, 4.0 / 3)).norm(), 0.0, 1e-12);
}

TEST(ContactRegion, PointedBottom) {
  // A tetrahedron standing on its apex (0,0,0) after mirroring z: one contact point.
  TriMesh m = cornerTetra(2, 2, 2);
  for (auto& v : m.vertices) v.z() = -v.z();
  for (auto& t : m.triangles) std::swap(t[1], t[2]);  // mirroring flips the orientation
  ASSERT_GT(meshMoments(m).v, 0);
  const ContactRegion cr = contactRegion(m);
  EXPECT_EQ(cr.ground_z, -2.0);
  EXPECT_TRUE(cr.pointed());
  ASSERT_EQ(cr.hull.size(), 1u);
  EXPECT_NEAR((cr.centroid - Eigen::Vector2d(0, 0)).norm(), 0.0, 1e-12);
}

}  // namespace
}  // namespace sfcarve
