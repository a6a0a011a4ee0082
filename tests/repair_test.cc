// The repair stage (repair.h): each defect class of downloaded and scanned models on a model of
// our own (mutations of the tower sample, generated spheres and a scan-like blob). Every
// expected figure is independent of the code under test: the clean model's own moments
// (divergence theorem on the unmodified mesh), or the union's volume and centre of mass by a
// column integration in this file (ray parity per vertical line, intervals of the shells
// united); the distance of the written surface to the union of two spheres in closed form.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "sfcarve/core/error.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/model/repair.h"
#include "test_columns.h"
#include "test_meshes.h"

namespace sfcarve {
namespace {

const std::string kTower = std::string(SFCARVE_SOURCE_DIR) + "/vdb_samples/tower.obj";

TriMesh tower() { return readMesh(kTower).mesh; }

size_t sizeBound(const TriMesh& input) {
  return std::max<size_t>(2 * input.triangles.size(), 50000);
}

void expectClosedOriented(const TriMesh& m) {
  const MeshTopology t = analyzeTopology(m);
  EXPECT_EQ(t.boundary_edges, 0u);
  EXPECT_EQ(t.nonmanifold_edges, 0u);
  EXPECT_EQ(t.misoriented_edges, 0u);
}

// The stand figures of a solid: the margin of its centre of mass in its contact section.
double standMargin(const TriMesh& m) {
  const ContactRegion c = contactRegion(m, ContactOptions{0.175, true});
  return signedMargin(c.hull, meshMoments(m).centreOfMass().head<2>());
}

// Repairs `dirty` and checks it against the clean model: same volume (0.5 %), centre of mass
// and stand margin, closed and oriented, within the size bound.
RepairResult expectLikeClean(const TriMesh& dirty, const TriMesh& clean) {
  const RepairResult r = repairMesh(dirty);
  expectClosedOriented(r.mesh);
  const Moments want = meshMoments(clean), got = meshMoments(r.mesh);
  EXPECT_NEAR(got.v, want.v, 0.005 * want.v);
  EXPECT_LT((got.centreOfMass() - want.centreOfMass()).norm(), 0.05);
  EXPECT_NEAR(standMargin(r.mesh), standMargin(clean), 0.05);
  EXPECT_LE(r.mesh.triangles.size(), sizeBound(dirty));
  return r;
}

TEST(Repair, CleanModelIsReturnedUnchanged) {
  const TriMesh m = tower();
  const RepairResult r = repairMesh(m);
  EXPECT_FALSE(r.changed);
  EXPECT_EQ(r.mesh.vertices, m.vertices);
  EXPECT_EQ(r.mesh.triangles, m.triangles);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Repair, ColumnIntegrationMatchesTheDivergenceTheoremOnTheCleanTower) {
  // The reference of the union tests, checked on a model whose volume is known.
  const TriMesh m = tower();
  const testing::ColumnFigures f = testing::columnUnion({&m}, 0.1);
  const Moments d = meshMoments(m);
  EXPECT_NEAR(f.volume, d.v, 0.001 * d.v);
  EXPECT_LT((f.com - d.centreOfMass()).norm(), 0.02);
}

TEST(Repair, InsideOutShellIsTurnedOutward) {
  const TriMesh clean = tower();
  TriMesh dirty = clean;
  for (auto& t : dirty.triangles) std::swap(t[1], t[2]);
  const RepairResult r = expectLikeClean(dirty, clean);
  EXPECT_EQ(r.flipped_shells, 1u);
  EXPECT_EQ(r.mesh.triangles.size(), clean.triangles.size());  // its own triangles
}

TEST(Repair, PartlyFlippedFacesAreOrientedAndKept) {
  const TriMesh clean = tower();
  TriMesh dirty = clean;
  std::mt19937 rng(3);
  for (auto& t : dirty.triangles)
    if (rng() % 10 < 3) std::swap(t[1], t[2]);  // 30 %
  ASSERT_GT(analyzeTopology(dirty).misoriented_edges, 1000u);
  const RepairResult r = expectLikeClean(dirty, clean);
  EXPECT_TRUE(r.reoriented);
  EXPECT_EQ(r.level_set_parts, 0u);
  EXPECT_EQ(r.mesh.triangles.size(), clean.triangles.size());
}

TEST(Repair, DuplicateShellIsDropped) {
  const TriMesh clean = tower();
  TriMesh dirty = clean;
  dirty.triangles.insert(dirty.triangles.end(), clean.triangles.begin(), clean.triangles.end());
  const RepairResult r = expectLikeClean(dirty, clean);
  EXPECT_EQ(r.duplicate_triangles, clean.triangles.size());
  EXPECT_EQ(r.mesh.triangles.size(), clean.triangles.size());
}

TEST(Repair, HolesAreClosedWithTheInputsOwnTriangles) {
  const TriMesh clean = tower();
  TriMesh dirty = clean;
  std::mt19937 rng(5);
  dirty.triangles.erase(std::remove_if(dirty.triangles.begin(), dirty.triangles.end(),
                                       [&](const auto&) { return rng() % 20 == 0; }),  // 5 %
                        dirty.triangles.end());
  ASSERT_GT(analyzeTopology(dirty).boundary_edges, 1000u);
  const RepairResult r = expectLikeClean(dirty, clean);
  EXPECT_GT(r.holes_filled, 100u);
  EXPECT_EQ(r.self_intersecting_kept, 0u);  // the patches do not cross the surface
  EXPECT_EQ(r.level_set_parts, 0u);
  EXPECT_LE(r.mesh.triangles.size(), clean.triangles.size() * 11 / 10);
}

TEST(Repair, NonManifoldFinIsRemoved) {
  const TriMesh clean = tower();
  for (const bool pair : {true, false}) {
    // Two triangles on one edge of the surface, sticking out (a zero-thickness fin), or one.
    TriMesh dirty = clean;
    const auto t = clean.triangles[clean.triangles.size() / 2];
    const Eigen::Vector3d& a = clean.vertices[size_t(t[0])];
    const Eigen::Vector3d& b = clean.vertices[size_t(t[1])];
    const Eigen::Vector3d c = (a + b + clean.vertices[size_t(t[2])]) / 3.0;
    const Eigen::Vector3d m = 0.5 * (a + b);
    dirty.vertices.push_back(m + 3.0 * (m - c));
    const int32_t p = int32_t(dirty.vertices.size() - 1);
    dirty.triangles.push_back({t[0], t[1], p});
    if (pair) dirty.triangles.push_back({t[1], t[0], p});
    ASSERT_EQ(analyzeTopology(dirty).nonmanifold_edges, 1u);
    const RepairResult r = expectLikeClean(dirty, clean);
    EXPECT_EQ(r.level_set_parts, 0u) << pair;
    EXPECT_EQ(r.mesh.triangles.size(), clean.triangles.size()) << pair;
  }
}

TEST(Repair, OverlappingCopiesBecomeTheirUnion) {
  const TriMesh one = tower();
  Eigen::Vector3d lo, hi;
  one.bounds(&lo, &hi);
  TriMesh two = one;
  for (auto& v : two.vertices) v += Eigen::Vector3d(0.35 * (hi.x() - lo.x()), 1.0, 0.0);
  TriMesh dirty = one;
  dirty.append(two);
  const testing::ColumnFigures want = testing::columnUnion({&one, &two}, 0.1);
  ASSERT_LT(want.volume, 0.9 * meshMoments(dirty).v);  // the sum counts the overlap twice
  const RepairResult r = repairMesh(dirty);
  expectClosedOriented(r.mesh);
  const Moments got = meshMoments(r.mesh);
  EXPECT_NEAR(got.v, want.volume, 0.005 * want.volume);
  EXPECT_LT((got.centreOfMass() - want.com).norm(), 0.05);
  EXPECT_EQ(r.unions, 1u);
  EXPECT_EQ(r.level_set_parts, 0u);
  EXPECT_LE(r.mesh.triangles.size(), sizeBound(dirty));
  EXPECT_EQ(analyzeTopology(r.mesh).shells.size(), 1u);
  // The union's own column figures agree with its divergence-theorem moments.
  const testing::ColumnFigures self = testing::columnUnion({&r.mesh}, 0.1);
  EXPECT_NEAR(self.volume, got.v, 0.002 * got.v);
}

// Two overlapping spheres (radius R, centres c1, c2) joined by a thin tube through their common
// part into one closed, oriented shell that intersects itself (its faces count the overlap
// twice).
TriMesh joinedSpheres(double R, const Eigen::Vector3d& c1, const Eigen::Vector3d& c2,
                      int subdiv = 4) {
  TriMesh a = testing::makeIcosphere(R, subdiv, c1), b = testing::makeIcosphere(R, subdiv, c2);
  // The triangles of a and b nearest the other centre, removed; a tube joins their loops.
  auto nearest = [](const TriMesh& m, const Eigen::Vector3d& q) {
    size_t best = 0;
    double d = 1e30;
    for (size_t t = 0; t < m.triangles.size(); ++t) {
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) c += m.vertices[size_t(m.triangles[t][size_t(k)])];
      if ((c / 3 - q).norm() < d) d = (c / 3 - q).norm(), best = t;
    }
    return best;
  };
  const size_t ta = nearest(a, c2), tb = nearest(b, c1);
  const auto la = a.triangles[ta], lb = b.triangles[tb];
  a.triangles.erase(a.triangles.begin() + long(ta));
  b.triangles.erase(b.triangles.begin() + long(tb));
  TriMesh dirty = a;
  const int32_t n = int32_t(a.vertices.size());
  dirty.append(b);
  // Loop a: la[0] la[1] la[2]; loop b reversed so the tube is a prism between them.
  for (int k = 0; k < 3; ++k) {
    const int32_t p = la[size_t(k)], q = la[size_t((k + 1) % 3)];
    const int32_t pb = n + lb[size_t((3 - k) % 3)], qb = n + lb[size_t((2 - k + 3) % 3)];
    dirty.triangles.push_back({q, p, pb});
    dirty.triangles.push_back({q, pb, qb});
  }
  if (!analyzeTopology(dirty).oriented()) {
    for (size_t t = dirty.triangles.size() - 6; t < dirty.triangles.size(); ++t)
      std::swap(dirty.triangles[t][1], dirty.triangles[t][2]);
  }
  return dirty;
}

// Corefinement cannot run on the joined spheres, so they come from the level set, decimated,
// within half a voxel of the union of the balls.
TEST(Repair, SelfIntersectingShellComesFromTheLevelSetWithinHalfAVoxel) {
  const double R = 10.0;
  const Eigen::Vector3d c1(0, 0, 0), c2(8, 0, 0);
  const TriMesh dirty = joinedSpheres(R, c1, c2);
  const MeshTopology dt = analyzeTopology(dirty);
  ASSERT_TRUE(dt.closed() && dt.oriented());
  ASSERT_EQ(dt.shells.size(), 1u);
  const double voxel = 0.2;
  RepairOptions o;
  o.voxel_mm = voxel;
  const RepairResult r = repairMesh(dirty, o);
  expectClosedOriented(r.mesh);
  EXPECT_EQ(r.level_set_parts, 1u);
  EXPECT_LE(r.mesh.triangles.size(), sizeBound(dirty));
  EXPECT_LT(r.mesh.triangles.size(), dirty.triangles.size());  // decimated
  const TriMesh sa = testing::makeIcosphere(R, 4, c1), sb = testing::makeIcosphere(R, 4, c2);
  const testing::ColumnFigures want = testing::columnUnion({&sa, &sb}, 0.1);
  EXPECT_NEAR(meshMoments(r.mesh).v, want.volume, 0.005 * want.volume);
  // Every vertex and triangle centre within half a voxel of the union of the two balls
  // (plus the facets' own distance to the sphere, < 0.02 mm at this subdivision).
  double worst = 0.0;
  auto sdf = [&](const Eigen::Vector3d& p) {
    return std::min((p - c1).norm() - R, (p - c2).norm() - R);
  };
  for (const auto& t : r.mesh.triangles) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const auto& p = r.mesh.vertices[size_t(t[size_t(k)])];
      worst = std::max(worst, std::abs(sdf(p)));
      c += p / 3.0;
    }
    worst = std::max(worst, std::abs(sdf(c)));
  }
  EXPECT_LE(worst, 0.5 * voxel + 0.02);
}

// A scan-like model: a lumpy blob whose bottom is open (a range scan sees no underside), with
// a few missing faces and stray triangles standing on edges of the surface (non-manifold).
TEST(Repair, OpenScanWithNonManifoldEdgesIsClosedWithItsOwnTriangles) {
  const TriMesh clean = testing::makeLumpyBlob(5);
  Eigen::Vector3d lo, hi;
  clean.bounds(&lo, &hi);
  const TriMesh dirty = testing::withScanDefects(
      clean, [&](const Eigen::Vector3d& p) { return p.z() < lo.z() + 1.2 && p.x() < -2; }, 250,
      60, 11);
  const MeshTopology dt = analyzeTopology(dirty);
  ASSERT_GT(dt.boundary_edges, 200u);
  ASSERT_GT(dt.nonmanifold_edges, 40u);
  const RepairResult r = expectLikeClean(dirty, clean);
  EXPECT_EQ(r.level_set_parts, 0u);
  EXPECT_LE(r.mesh.triangles.size(), clean.triangles.size() + 100);
}

TEST(Repair, AnOpenSheetIsAnErrorThatNamesIt) {
  // A flat square sheet: it bounds nothing.
  TriMesh sheet;
  sheet.vertices = {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  try {
    repairMesh(sheet);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBadInput);
    EXPECT_NE(std::string(e.what()).find("encloses no volume"), std::string::npos) << e.what();
  }
}

TEST(Repair, SameResultAtOneAndTwoThreads) {
  // The level set (TBB inside OpenVDB) and CGAL's steps give the same mesh at any thread count.
  const TriMesh dirty = joinedSpheres(5.0, {0, 0, 0}, {4, 0, 0}, 3);
  RepairOptions o;
  o.voxel_mm = 0.5;
  RepairResult one, two;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = repairMesh(dirty, o);
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    two = repairMesh(dirty, o);
  }
  EXPECT_EQ(one.level_set_parts, 1u);
  EXPECT_EQ(one.mesh.vertices, two.mesh.vertices);
  EXPECT_EQ(one.mesh.triangles, two.mesh.triangles);
}

TEST(Repair, BadOptionsAreRefused) {
  RepairOptions o;
  o.voxel_mm = -1;
  std::string err;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_NE(err.find("voxel_mm"), std::string::npos);
  o = RepairOptions();
  o.self_intersection_volume_tol = 1.5;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_THROW(repairMesh(tower(), o), Error);
}

}  // namespace
}  // namespace sfcarve
