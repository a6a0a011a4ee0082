// Tests of the independent printability / mass-property checker. Every fixture is built here
// from geometry whose expected verdict follows from the construction (angles, nesting), and
// mass properties are compared with closed-form values computed independently.
#include "sfcarve/check/verify.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "sfcarve/check/gcode.h"
#include "sfcarve/core/error.h"
#include "sfcarve/lattice/lattice_geometry.h"

namespace sfcarve {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

// Signed volume by tetrahedra from the origin (independent of body.h).
double signedVolume(const TriMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles)
    v += m.vertices[t[0]].dot(m.vertices[t[1]].cross(m.vertices[t[2]])) / 6.0;
  return v;
}

// A hexahedron from 8 corners indexed c = i + 2j + 4k (i along the first edge, ...), outward
// when the corners form a positively oriented (possibly distorted) cube.
TriMesh hexahedron(const std::array<Vector3d, 8>& c) {
  TriMesh m;
  m.vertices.assign(c.begin(), c.end());
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : q) {
    m.triangles.push_back({f[0], f[1], f[2]});
    m.triangles.push_back({f[0], f[2], f[3]});
  }
  return m;
}

TriMesh box(const Vector3d& lo, const Vector3d& hi) {
  std::array<Vector3d, 8> c;
  for (int k = 0; k < 8; ++k)
    c[k] = Vector3d(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  return hexahedron(c);
}

// The support-free cell o + A [0,1]^3 of the 30-degree lattice (all faces 30 deg from vertical).
TriMesh rhombohedron(const LatticeGeometry& g, const Vector3d& o) {
  std::array<Vector3d, 8> c;
  for (int k = 0; k < 8; ++k)
    c[k] = o + g.A * Vector3d(k & 1 ? 1 : 0, k & 2 ? 1 : 0, k & 4 ? 1 : 0);
  return hexahedron(c);
}

// Solid of revolution of a profile (r_i, z_i) from an axis point to an axis point,
// approximated by an n-gon; oriented outward.
TriMesh revolve(const std::vector<Vector2d>& profile, const Vector2d& axis_xy, int n) {
  TriMesh m;
  const int rings = int(profile.size()) - 2;
  m.vertices.push_back(Vector3d(axis_xy.x(), axis_xy.y(), profile.front().y()));
  for (int r = 1; r <= rings; ++r)
    for (int k = 0; k < n; ++k) {
      const double a = 2.0 * M_PI * k / n;
      m.vertices.push_back(Vector3d(axis_xy.x() + profile[r].x() * std::cos(a),
                                    axis_xy.y() + profile[r].x() * std::sin(a), profile[r].y()));
    }
  m.vertices.push_back(Vector3d(axis_xy.x(), axis_xy.y(), profile.back().y()));
  const int top = int(m.vertices.size()) - 1;
  auto ring = [&](int r, int k) { return 1 + (r - 1) * n + (k % n); };
  for (int k = 0; k < n; ++k) {
    m.triangles.push_back({0, ring(1, k + 1), ring(1, k)});
    for (int r = 1; r < rings; ++r) {
      m.triangles.push_back({ring(r, k), ring(r, k + 1), ring(r + 1, k + 1)});
      m.triangles.push_back({ring(r, k), ring(r + 1, k + 1), ring(r + 1, k)});
    }
    m.triangles.push_back({top, ring(rings, k), ring(rings, k + 1)});
  }
  if (signedVolume(m) < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

TriMesh icosphere(const Vector3d& centre, double radius, int level) {
  TriMesh m;
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                             {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                             {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<std::array<int32_t, 3>> g;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      g.push_back({tri[0], a, c});
      g.push_back({tri[1], b, a});
      g.push_back({tri[2], c, b});
      g.push_back({a, b, c});
    }
    f = g;
  }
  for (const auto& p : v) m.vertices.push_back(centre + radius * p);
  m.triangles = f;
  if (signedVolume(m) < 0)
    for (auto& tri : m.triangles) std::swap(tri[1], tri[2]);
  return m;
}

// Outer cube [0, 30]^3 with `voids` appended as inward-facing shells.
TriMesh cubeWith(const std::vector<TriMesh>& voids, const std::vector<TriMesh>& solids = {}) {
  TriMesh m = box(Vector3d(0, 0, 0), Vector3d(30, 30, 30));
  for (const auto& v : voids) m.append(v, /*flip=*/true);
  for (const auto& s : solids) m.append(s, /*flip=*/false);
  return m;
}

LatticeGeometry lattice30() { return LatticeGeometry::make(10.0, 30.0); }

// The 30-degree rhombohedral cell centred in the cube.
TriMesh centredCell() {
  const LatticeGeometry g = lattice30();
  const Vector3d centre(15, 15, 15);
  return rhombohedron(g, centre - g.A * Vector3d(0.5, 0.5, 0.5));
}

// ---------------------------------------------------------------------------------------

TEST(VerifyOptions, Validation) {
  VerifyOptions o;
  std::string err;
  EXPECT_TRUE(o.IsValid(&err));
  o.layer_mm = 0;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_FALSE(err.empty());
  o = {};
  o.pixel_mm = -1;
  EXPECT_FALSE(o.IsValid(&err));
  o = {};
  o.max_overhang_deg = 90;
  EXPECT_FALSE(o.IsValid(&err));
  o = {};
  o.contact_eps_mm = std::nan("");
  EXPECT_FALSE(o.IsValid(&err));
  // The spin limits are refused alike for a mesh and for G-code (GcodeOptions), each with the
  // same message.
  for (int k = 0; k < 5; ++k) {
    VerifyOptions v;
    GcodeOptions g;
    const auto set = [k](auto* x) {
      if (k == 0) x->max_spin_energy = std::nan("");
      if (k == 1) x->max_axis_angle_deg = 91.0;
      if (k == 2) x->max_com_offset_mm = HUGE_VAL;
      if (k == 3) x->spin_axis = -1;
      if (k == 4) x->spin_point = Vector3d(0, std::nan(""), 0);
    };
    set(&v);
    set(&g);
    std::string ev, eg;
    EXPECT_FALSE(v.IsValid(&ev)) << k;
    EXPECT_FALSE(g.IsValid(&eg)) << k;
    EXPECT_FALSE(ev.empty()) << k;
    EXPECT_NE(eg.find(ev), std::string::npos) << k << ": " << eg << " / " << ev;
  }
  o = {};
  o.layer_mm = -1;
  EXPECT_THROW(verifyMesh(box(Vector3d(0, 0, 0), Vector3d(1, 1, 1)), o), Error);
  EXPECT_THROW(verifyMesh(TriMesh{}, VerifyOptions{}), Error);
}

TEST(VerifyTopology, SolidCubePassesAndHasOneShell) {
  const VerifyReport r = verifyMesh(box(Vector3d(0, 0, 0), Vector3d(10, 10, 10)));
  EXPECT_TRUE(r.topology.closed);
  EXPECT_TRUE(r.topology.oriented);
  EXPECT_EQ(r.topology.shells.size(), 1u);
  EXPECT_EQ(r.topology.void_shells, 0u);
  EXPECT_EQ(r.print.layers, 50);
  EXPECT_EQ(r.print.islands_void.regions, 0u);
  EXPECT_EQ(r.print.overhang_void.regions, 0u);
  EXPECT_EQ(r.print.islands_external.regions, 0u);
  EXPECT_EQ(r.print.overhang_external.regions, 0u);
  EXPECT_TRUE(r.passed()) << r.summary();
}

TEST(VerifyTopology, OpenMeshIsNotClosed) {
  TriMesh m = box(Vector3d(0, 0, 0), Vector3d(10, 10, 10));
  m.triangles.resize(10);  // drop the last face (two triangles)
  const VerifyReport r = verifyMesh(m);
  EXPECT_FALSE(r.topology.closed);
  EXPECT_EQ(r.topology.boundary_edges, 4u);
  EXPECT_FALSE(r.passed());
}

TEST(VerifyTopology, FlippedTriangleIsNotOriented) {
  TriMesh m = box(Vector3d(0, 0, 0), Vector3d(10, 10, 10));
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  const VerifyReport r = verifyMesh(m);
  EXPECT_TRUE(r.topology.closed);
  EXPECT_FALSE(r.topology.oriented);
  EXPECT_FALSE(r.passed());
}

TEST(VerifyTopology, TriangleSoupIsWelded) {
  TriMesh soup;
  const TriMesh m = box(Vector3d(0, 0, 0), Vector3d(10, 10, 10));
  for (const auto& t : m.triangles) {
    const int32_t b = int32_t(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(m.vertices[t[k]]);
    soup.triangles.push_back({b, b + 1, b + 2});
  }
  const VerifyReport r = verifyMesh(soup);
  EXPECT_TRUE(r.topology.closed);
  EXPECT_EQ(r.topology.vertices, 8u);
  EXPECT_TRUE(r.passed()) << r.summary();
}

// ---------------------------------------------------------------------------------------
// Mass properties.

// Inertia about `c` of a box with unit density.
Matrix3d boxInertiaAbout(const Vector3d& lo, const Vector3d& hi, const Vector3d& c) {
  const Vector3d w = hi - lo;
  const double m = w.prod();
  Matrix3d I = Matrix3d::Zero();
  I(0, 0) = m * (w.y() * w.y() + w.z() * w.z()) / 12.0;
  I(1, 1) = m * (w.x() * w.x() + w.z() * w.z()) / 12.0;
  I(2, 2) = m * (w.x() * w.x() + w.y() * w.y()) / 12.0;
  const Vector3d d = 0.5 * (lo + hi) - c;
  return I + m * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
}

TEST(VerifyMass, HollowCubeMatchesClosedForm) {
  const Vector3d vlo(5, 8, 10), vhi(15, 18, 20);
  const VerifyReport r = verifyMesh(cubeWith({box(vlo, vhi)}));
  EXPECT_EQ(r.topology.shells.size(), 2u);
  EXPECT_EQ(r.topology.void_shells, 1u);
  const double V = 27000.0 - 1000.0;
  EXPECT_NEAR(r.mass.volume_mm3, V, 1e-9 * V);
  const Vector3d com = (27000.0 * Vector3d(15, 15, 15) - 1000.0 * Vector3d(10, 13, 15)) / V;
  EXPECT_LT((r.mass.centre_of_mass - com).norm(), 1e-9);
  const Matrix3d I = boxInertiaAbout(Vector3d(0, 0, 0), Vector3d(30, 30, 30), com) -
                     boxInertiaAbout(vlo, vhi, com);
  EXPECT_LT((r.mass.inertia - I).norm(), 1e-9 * I.norm()) << r.mass.inertia << "\n" << I;
  // Principal moments are the eigenvalues: check I a = lambda a for each axis.
  for (int k = 0; k < 3; ++k) {
    const Vector3d a = r.mass.principal_axes.col(k);
    EXPECT_NEAR(a.norm(), 1.0, 1e-12);
    EXPECT_LT((I * a - r.mass.principal_moments(k) * a).norm(), 1e-9 * I.norm());
  }
  EXPECT_LE(r.mass.principal_moments(0), r.mass.principal_moments(1));
  EXPECT_LE(r.mass.principal_moments(1), r.mass.principal_moments(2));
}

TEST(VerifyMass, IcosphereIsBoundedByInscribedAndCircumscribedBalls) {
  const Vector3d c(1, 2, 3);
  const double R = 20.0;
  double prev_err = 1e300;
  for (int level = 2; level <= 4; ++level) {
    const TriMesh m = icosphere(c, R, level);
    // Inscribed radius: smallest distance from the centre to a face plane.
    double r_in = R;
    for (const auto& t : m.triangles) {
      const Vector3d a = m.vertices[t[0]] - c, b = m.vertices[t[1]] - c, d = m.vertices[t[2]] - c;
      const Vector3d n = (b - a).cross(d - a).normalized();
      r_in = std::min(r_in, std::abs(n.dot(a)));
    }
    VerifyOptions o;
    o.layer_mm = 0.5;
    o.pixel_mm = 0.2;
    const VerifyReport r = verifyMesh(m, o);
    const double vb = 4.0 / 3.0 * M_PI;
    EXPECT_GT(r.mass.volume_mm3, vb * std::pow(r_in, 3));
    EXPECT_LT(r.mass.volume_mm3, vb * std::pow(R, 3));
    EXPECT_LT((r.mass.centre_of_mass - c).norm(), 1e-9 * R);
    const double ib = 8.0 / 15.0 * M_PI;
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(r.mass.inertia(k, k), ib * std::pow(r_in, 5));
      EXPECT_LT(r.mass.inertia(k, k), ib * std::pow(R, 5));
    }
    const double err = std::abs(r.mass.volume_mm3 - vb * R * R * R);
    EXPECT_LT(err, prev_err);  // converges with refinement
    prev_err = err;
    EXPECT_TRUE(r.topology.closed && r.topology.oriented);
    // A sphere has no voids: only its lower half overhangs (outside, informational).
    EXPECT_EQ(r.print.islands_void.regions, 0u);
    EXPECT_EQ(r.print.overhang_void.regions, 0u);
    EXPECT_GT(r.print.overhang_external.regions, 0u);
    for (const auto& w : r.print.overhang_external.worst) EXPECT_LT(w.z_mm, c.z());
    EXPECT_TRUE(r.passed()) << r.summary();
  }
  EXPECT_LT(prev_err / (4.0 / 3.0 * M_PI * R * R * R), 0.01);
}

// ---------------------------------------------------------------------------------------
// Printability over voids.

TEST(VerifyPrint, FlatCeilingVoidFails) {
  const VerifyReport r = verifyMesh(cubeWith({box(Vector3d(10, 10, 10), Vector3d(20, 20, 20))}));
  EXPECT_TRUE(r.topology.closed && r.topology.oriented);
  EXPECT_EQ(r.topology.void_shells, 1u);
  EXPECT_EQ(r.print.islands_void.regions, 0u);  // the ceiling hangs on the walls
  ASSERT_GT(r.print.overhang_void.regions, 0u);
  EXPECT_EQ(r.print.overhang_void.layers, 1u);  // only the first layer of the ceiling
  const LayerDefects& w = r.print.overhang_void.worst.at(0);
  EXPECT_GT(w.z_mm, 20.0);
  EXPECT_LT(w.z_mm, 20.2 + 1e-9);
  EXPECT_NEAR(w.largest.centroid_mm.x(), 15.0, 0.1);
  EXPECT_NEAR(w.largest.centroid_mm.y(), 15.0, 0.1);
  // Everything farther than the limit from the walls: (10 - 2 limit)^2 up to a pixel.
  const double side = 10.0 - 2.0 * r.print.overhang_limit_mm;
  EXPECT_NEAR(w.area_mm2, side * side, 4 * side * 0.05 + 0.01);
  EXPECT_EQ(r.print.overhang_external.regions, 0u);
  EXPECT_FALSE(r.passed());
}

TEST(VerifyPrint, RhombohedralVoidWith30DegreeWallsPasses) {
  const TriMesh cell = centredCell();
  ASSERT_GT(signedVolume(cell), 0.0);
  const VerifyReport r = verifyMesh(cubeWith({cell}));
  EXPECT_TRUE(r.topology.closed && r.topology.oriented);
  ASSERT_EQ(r.topology.shells.size(), 2u);
  EXPECT_EQ(r.topology.void_shells, 1u);
  EXPECT_NEAR(r.mass.volume_mm3, 27000.0 - lattice30().det(), 1e-6);
  EXPECT_EQ(r.print.islands_void.regions, 0u) << r.summary();
  EXPECT_EQ(r.print.overhang_void.regions, 0u) << r.summary();
  EXPECT_TRUE(r.passed()) << r.summary();
  // The same void still passes with a finer raster and at another layer phase.
  VerifyOptions o;
  o.pixel_mm = 0.02;
  o.layer_mm = 0.13;
  EXPECT_TRUE(verifyMesh(cubeWith({cell}), o).passed());
  // ... but fails when only 10 deg overhang is allowed (30 deg walls).
  o = {};
  o.max_overhang_deg = 10;
  o.layer_mm = 1.0;  // limit 1*tan(10)+0.05 = 0.23 mm < 1*tan(30) = 0.58 mm per layer
  EXPECT_GT(verifyMesh(cubeWith({cell}), o).print.overhang_void.regions, 0u);
}

TEST(VerifyPrint, FloatingSlabInsideVoidIsAnIsland) {
  const Vector3d c(15, 15, 15);
  const TriMesh slab = box(c - Vector3d(1.5, 1.0, 0.5), c + Vector3d(1.5, 1.0, 0.5));
  const VerifyReport r = verifyMesh(cubeWith({centredCell()}, {slab}));
  EXPECT_TRUE(r.topology.closed && r.topology.oriented);
  EXPECT_EQ(r.topology.shells.size(), 3u);
  EXPECT_EQ(r.topology.void_shells, 1u);
  ASSERT_EQ(r.print.islands_void.regions, 1u) << r.summary();
  const LayerDefects& w = r.print.islands_void.worst.at(0);
  EXPECT_GE(w.z_mm, 14.5 - 1e-9);  // the first layer whose centre reaches the slab
  EXPECT_LT(w.z_mm, 14.7 + 1e-9);
  EXPECT_NEAR(w.largest.centroid_mm.x(), 15.0, 0.05);
  EXPECT_NEAR(w.largest.centroid_mm.y(), 15.0, 0.05);
  EXPECT_NEAR(w.area_mm2, 3.0 * 2.0, 0.3);
  EXPECT_NEAR(w.largest.lo_mm.x(), 13.5, 0.06);
  EXPECT_NEAR(w.largest.hi_mm.y(), 16.0, 0.06);
  EXPECT_FALSE(r.passed());
}

// A diamond-shaped void of revolution with 30-degree walls: from the bottom point up to a ring
// of radius 6 and back to a point. With `stalactite`, the ceiling instead rises to a ring of
// radius 2 and comes down to a tip of material pointing into the void.
TriMesh diamondVoid(bool stalactite) {
  const double t30 = std::tan(30.0 * M_PI / 180.0);
  const double z0 = 6, R = 6, z1 = z0 + R / t30;  // the floor: any angle is fine
  std::vector<Vector2d> prof = {{0, z0}, {R, z1}};
  if (stalactite) {
    const double r2 = 2.0, z2 = z1 + (R - r2) / t30;
    prof.push_back({r2, z2});
    prof.push_back({0, z2 - 3.0});  // the tip, 3 mm below the ring, inside the void
  } else {
    prof.push_back({0, z1 + R / t30});
  }
  return revolve(prof, Vector2d(15, 15), 48);
}

TEST(VerifyPrint, DownwardTipOfMaterialFails) {
  const TriMesh plain = diamondVoid(false), tip = diamondVoid(true);
  Vector3d lo, hi;
  tip.bounds(&lo, &hi);
  ASSERT_LT(hi.z(), 29.0);
  ASSERT_GT(signedVolume(tip), 0.0);
  const VerifyReport rp = verifyMesh(cubeWith({plain}));
  EXPECT_TRUE(rp.passed()) << rp.summary();
  const VerifyReport rt = verifyMesh(cubeWith({tip}));
  EXPECT_TRUE(rt.topology.closed && rt.topology.oriented);
  ASSERT_GT(rt.print.islands_void.regions, 0u) << rt.summary();
  const LayerDefects& w = rt.print.islands_void.worst.at(0);
  const double z_tip = tip.vertices.back().z();
  EXPECT_GT(w.z_mm, z_tip);
  EXPECT_LT(w.z_mm, z_tip + 1.0);
  EXPECT_NEAR(w.largest.centroid_mm.x(), 15.0, 0.1);
  EXPECT_NEAR(w.largest.centroid_mm.y(), 15.0, 0.1);
  EXPECT_FALSE(rt.passed());
}

// A box void [10,20]x[10,20] from z = 5 whose ceiling rises from z = 10 at x = 10 at
// 60 degrees from vertical (30 degrees above horizontal).
TriMesh slopedCeilingVoid() {
  const double t = std::tan(30.0 * M_PI / 180.0);
  std::array<Vector3d, 8> c;
  for (int k = 0; k < 8; ++k) {
    const double x = k & 1 ? 20 : 10, y = k & 2 ? 20 : 10;
    c[k] = Vector3d(x, y, k & 4 ? 10.0 + (x - 10.0) * t : 5.0);
  }
  return hexahedron(c);
}

TEST(VerifyPrint, SixtyDegreeCeilingFailsAt45AndPassesAt65) {
  const TriMesh m = cubeWith({slopedCeilingVoid()});
  VerifyOptions o;
  o.max_overhang_deg = 45;
  const VerifyReport r45 = verifyMesh(m, o);
  EXPECT_EQ(r45.print.islands_void.regions, 0u);
  EXPECT_GT(r45.print.overhang_void.regions, 0u);
  // Every layer of the sloped ceiling overhangs: z in (10, 10 + 10 tan 30).
  EXPECT_GT(r45.print.overhang_void.layers, 20u);
  for (const auto& w : r45.print.overhang_void.worst) {
    EXPECT_GT(w.z_mm, 10.0);
    EXPECT_LT(w.z_mm, 10.0 + 10.0 * std::tan(30.0 * M_PI / 180.0) + 0.2);
  }
  EXPECT_FALSE(r45.passed());
  o.max_overhang_deg = 65;
  const VerifyReport r65 = verifyMesh(m, o);
  EXPECT_TRUE(r65.passed()) << r65.summary();
}

// Rotates a mesh about the vertical axis through (15, 15) and shifts it.
TriMesh moved(TriMesh m, double deg, const Vector3d& shift) {
  const double a = deg * M_PI / 180.0, c = std::cos(a), s = std::sin(a);
  for (auto& v : m.vertices) {
    const double x = v.x() - 15, y = v.y() - 15;
    v = Vector3d(15 + c * x - s * y, 15 + s * x + c * y, v.z()) + shift;
  }
  return m;
}

// No false positives from the raster or the layer phase: the 30-degree cell (pointed bottom
// and top) passes at many rotations, shifts, layer heights and pixel sizes, and the 60-degree
// ceiling fails at 45 degrees in all of them.
TEST(VerifyPrint, VerdictsAreStableUnderRotationShiftAndResolution) {
  int runs = 0;
  for (double deg : {0.0, 17.0, 45.0, 90.0})
    for (double dz : {0.0, 0.05, 0.1001, 0.137})
      for (double layer : {0.1, 0.2, 0.3}) {
        const double pixel = runs % 2 ? 0.05 : 0.037;
        VerifyOptions o;
        o.layer_mm = layer;
        o.pixel_mm = pixel;
        const Vector3d shift(0.013 * runs, 0.021 * runs, dz);
        const VerifyReport good = verifyMesh(cubeWith({moved(centredCell(), deg, shift)}), o);
        EXPECT_TRUE(good.passed()) << deg << " " << dz << " " << layer << "\n" << good.summary();
        const VerifyReport bad = verifyMesh(cubeWith({moved(slopedCeilingVoid(), deg, shift)}), o);
        EXPECT_EQ(bad.print.islands_void.regions, 0u) << bad.summary();
        EXPECT_GT(bad.print.overhang_void.regions, 0u) << deg << " " << dz << " " << layer;
        ++runs;
      }
}

TEST(VerifyPrint, ResultDoesNotDependOnThreads) {
  const TriMesh m = cubeWith({diamondVoid(true), box(Vector3d(3, 3, 3), Vector3d(8, 8, 8))},
                             {box(Vector3d(5, 5, 5), Vector3d(6, 6, 6))});
  std::string one, two;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = verifyMesh(m).toJson().dump();
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    two = verifyMesh(m).toJson().dump();
  }
  EXPECT_EQ(one, two);
}

// ---------------------------------------------------------------------------------------
// Stand and spin.

TEST(VerifyStand, LeaningPrismFallsUprightBoxStands) {
  VerifyOptions o;
  o.stand = true;
  const VerifyReport up = verifyMesh(box(Vector3d(0, 0, 0), Vector3d(40, 20, 10)), o);
  ASSERT_TRUE(up.has_stand);
  EXPECT_NEAR(up.stand.margin_mm, 10.0, 1e-9);
  EXPECT_NEAR(up.stand.support_area_mm2, 800.0, 1e-9);
  EXPECT_TRUE(up.stand.stands);
  EXPECT_TRUE(up.passed()) << up.summary();

  // Bottom [0,10]^2 at z = 0, top shifted by 30 mm in x at z = 20: com x = 5 + 15 = 20.
  std::array<Vector3d, 8> c;
  for (int k = 0; k < 8; ++k)
    c[k] = Vector3d((k & 1 ? 10 : 0) + (k & 4 ? 30 : 0), k & 2 ? 10 : 0, k & 4 ? 20 : 0);
  const TriMesh lean = hexahedron(c);
  const VerifyReport r = verifyMesh(lean, o);
  EXPECT_NEAR(r.mass.centre_of_mass.x(), 20.0, 1e-9);
  // The contact is the section at 0.175 mm (half a 0.35 mm first layer): the sides lean 1.5 mm
  // per mm, so it spans x in [0.2625, 10.2625] and the com is 9.7375 mm outside it.
  EXPECT_NEAR(r.stand.margin_mm, -(20.0 - 10.2625), 1e-9);
  EXPECT_FALSE(r.stand.stands);
  EXPECT_FALSE(r.passed());
  // Without --stand the leaning prism prints (its overhang is outside, informational).
  const VerifyReport r2 = verifyMesh(lean);
  EXPECT_GT(r2.print.overhang_external.regions, 0u);
  EXPECT_TRUE(r2.passed()) << r2.summary();
}

TEST(VerifySpin, FlatBoxClosedForm) {
  VerifyOptions o;
  o.spin = true;
  // 40 x 40 x 10 box: I11 = I22 = m (40^2 + 10^2) / 12, I33 = m (40^2 + 40^2) / 12.
  const VerifyReport r = verifyMesh(box(Vector3d(0, 0, 0), Vector3d(40, 40, 10)), o);
  ASSERT_TRUE(r.has_spin);
  const double e = 2.0 * std::pow(1700.0 / 3200.0, 2);
  EXPECT_NEAR(r.spin.e_spin, e, 1e-9);
  EXPECT_NEAR(r.spin.e_axis, 0.0, 1e-12);
  EXPECT_NEAR(r.spin.axis_angle_deg, 0.0, 1e-6);
  EXPECT_NEAR(r.spin.com_offset_mm, 0.0, 1e-9);
  EXPECT_FALSE(r.spin.pointed);
  EXPECT_TRUE(r.passed());
  // A tall box spins about a horizontal axis: the largest axis is 90 deg from z.
  const VerifyReport t = verifyMesh(box(Vector3d(0, 0, 0), Vector3d(10, 20, 40)), o);
  EXPECT_NEAR(t.spin.axis_angle_deg, 90.0, 1e-6);
  o.max_axis_angle_deg = 10;
  EXPECT_FALSE(verifyMesh(box(Vector3d(0, 0, 0), Vector3d(10, 20, 40)), o).passed());
}

TEST(VerifySpin, PointedBottomUsesLowestPoint) {
  VerifyOptions o;
  o.spin = true;
  // An upside-down cone of revolution with its tip at (3, 4, 0), com on the axis.
  const TriMesh cone = revolve({{0, 0}, {10, 10}, {0, 10}}, Vector2d(3, 4), 64);
  // At the default contact height the tip's section is a small disc around the axis, whose
  // centre is the spin point; with a contact height of 0 the tip is a point.
  const VerifyReport disc = verifyMesh(cone, o);
  EXPECT_NEAR(disc.spin.spin_point_mm.x(), 3.0, 1e-9);
  EXPECT_NEAR(disc.spin.spin_point_mm.y(), 4.0, 1e-9);
  o.contact_eps_mm = 0.0;
  const VerifyReport r = verifyMesh(cone, o);
  EXPECT_TRUE(r.spin.pointed);
  EXPECT_NEAR(r.spin.spin_point_mm.x(), 3.0, 1e-12);
  EXPECT_NEAR(r.spin.spin_point_mm.y(), 4.0, 1e-12);
  EXPECT_LT(r.spin.com_offset_mm, 1e-9);
  EXPECT_NEAR(r.spin.axis_angle_deg, 0.0, 1e-6);
  // Cone (tip down, height h, radius a), about the com: I33 = 3/10 m a^2,
  // I11 = I22 = 3/20 m a^2 + 3/80 m h^2; with a = h = 10 -> I11/I33 = 0.625 (64-gon ~).
  EXPECT_NEAR(r.spin.e_spin, 2.0 * 0.625 * 0.625, 0.01);
}

// A yo-yo axis (x or y) through the bounding-box centre or a given point, and the com
// tolerance: figures about the chosen axis (closed form of a box), failures by threshold.
TEST(VerifySpin, HorizontalAxisAndComTolerance) {
  VerifyOptions o;
  o.spin = true;
  o.spin_axis = 0;
  // Box 10 x 40 x 40 (a disc about x): I_xx = m (40^2 + 40^2) / 12 = the largest.
  const TriMesh disc = box(Vector3d(0, 0, 0), Vector3d(10, 40, 40));
  const VerifyReport r = verifyMesh(disc, o);
  ASSERT_TRUE(r.has_spin);
  EXPECT_EQ(r.spin.axis, 0);
  EXPECT_NEAR((r.spin.axis_point_mm - Vector3d(5, 20, 20)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.spin.e_spin, 2.0 * std::pow(1700.0 / 3200.0, 2), 1e-9);
  EXPECT_NEAR(r.spin.e_axis, 0.0, 1e-12);
  EXPECT_NEAR(r.spin.axis_angle_deg, 0.0, 1e-6);
  EXPECT_NEAR(r.spin.com_offset_mm, 0.0, 1e-9);
  EXPECT_TRUE(r.passed()) << r.summary();
  // About y it is a 90 deg miss; an axis point 0.3 mm off in z (offsets along x do not count).
  o.spin_point = Vector3d(-7.0, 20.0, 20.3);
  o.max_com_offset_mm = 0.1;
  const VerifyReport off = verifyMesh(disc, o);
  EXPECT_NEAR(off.spin.com_offset_mm, 0.3, 1e-9);
  ASSERT_FALSE(off.passed());
  EXPECT_NE(off.failures[0].find("centre of mass is 0.3000 mm from the spin axis"), std::string::npos)
      << off.failures[0];
  o.max_com_offset_mm = 0.5;
  EXPECT_TRUE(verifyMesh(disc, o).passed());
  o.spin_axis = 1;
  o.max_axis_angle_deg = 1.0;
  const VerifyReport y = verifyMesh(disc, o);
  EXPECT_NEAR(y.spin.axis_angle_deg, 90.0, 1e-6);
  EXPECT_FALSE(y.passed());
  o.spin_axis = 3;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
}

// ---------------------------------------------------------------------------------------
// Report formats and the CLI.

TEST(VerifyReport, JsonAndSummary) {
  VerifyOptions o;
  o.stand = o.spin = true;
  const VerifyReport r = verifyMesh(cubeWith({box(Vector3d(10, 10, 10), Vector3d(20, 20, 20))}), o);
  const nlohmann::json j = r.toJson();
  EXPECT_FALSE(j["passed"].get<bool>());
  EXPECT_EQ(j["topology"]["void_shells"].get<int>(), 1);
  EXPECT_GT(j["print"]["overhang_over_voids"]["regions"].get<int>(), 0);
  EXPECT_EQ(j["print"]["overhang_over_voids"]["worst_layers"].size(),
            r.print.overhang_void.worst.size());
  EXPECT_NEAR(j["mass"]["volume_mm3"].get<double>(), 26000.0, 1e-6);
  EXPECT_TRUE(j.contains("stand"));
  EXPECT_TRUE(j.contains("spin"));
  const std::string s = r.summary();
  EXPECT_NE(s.find("FAIL"), std::string::npos);
  EXPECT_NE(s.find("overhang over voids"), std::string::npos);
}

void writeAsciiStl(const std::string& path, const TriMesh& m) {
  std::ofstream f(path);
  f.precision(17);
  f << "solid test\n";
  for (const auto& t : m.triangles) {
    f << " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Vector3d& v = m.vertices[t[k]];
      f << "   vertex " << v.x() << " " << v.y() << " " << v.z() << "\n";
    }
    f << "  endloop\n endfacet\n";
  }
  f << "endsolid test\n";
}

int run(const std::string& args) {
  const std::string cmd =
      std::string(SFCARVE_BINARY_DIR) + "/bin/sfcarve verify " + args + " > /dev/null 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

TEST(VerifyCli, ExitCodes) {
  const std::string bin = std::string(SFCARVE_BINARY_DIR) + "/bin/sfcarve";
  ASSERT_TRUE(std::ifstream(bin).good()) << "build the sfcarve target first: " << bin;
  const std::string dir = ::testing::TempDir();
  const std::string good = dir + "/verify_good.stl", bad = dir + "/verify_bad.stl";
  const std::string json = dir + "/verify_bad.json";
  writeAsciiStl(good, cubeWith({centredCell()}));
  writeAsciiStl(bad, cubeWith({box(Vector3d(10, 10, 10), Vector3d(20, 20, 20))}));
  std::remove(json.c_str());
  EXPECT_EQ(run(good), 0);
  EXPECT_EQ(run(bad + " --json " + json), 1);
  {
    std::ifstream f(json);
    ASSERT_TRUE(f.good());
    const nlohmann::json j = nlohmann::json::parse(f);
    EXPECT_FALSE(j["passed"].get<bool>());
    EXPECT_EQ(j["topology"]["void_shells"].get<int>(), 1);
  }
  EXPECT_EQ(run(dir + "/does_not_exist.stl"), 2);
  EXPECT_EQ(run(good + " --layer -1"), 2);
  EXPECT_EQ(run(good + " --no-such-option"), 2);
  EXPECT_EQ(run("--help"), 0);
  EXPECT_EQ(run(good + " --stand --spin --threads 1"), 0);
}

}  // namespace
}  // namespace sfcarve
