// Mesh clean-up operations on small hand-made meshes whose answers are known by construction.
#include "sfcarve/mesh_cleanup.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <map>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "test_meshes.h"

namespace sfcarve {
namespace {

using Points = std::vector<Eigen::Vector3d>;

// Every directed edge used once and its reverse once: closed, 2-manifold edges, oriented.
bool closedAndOriented(const TriangleList& tris) {
  std::map<std::pair<int32_t, int32_t>, int> count;
  for (const auto& t : tris)
    for (int e = 0; e < 3; ++e) ++count[{t[e], t[(e + 1) % 3]}];
  for (const auto& [edge, n] : count) {
    const auto rev = count.find({edge.second, edge.first});
    if (n != 1 || rev == count.end() || rev->second != 1) return false;
  }
  return true;
}

double signedVolume(const Points& xs, const TriangleList& tris) {
  double v = 0.0;
  for (const auto& t : tris) v += xs[t[0]].dot(xs[t[1]].cross(xs[t[2]])) / 6.0;
  return v;
}

double area(const Points& xs, const TriangleList& tris) {
  double a = 0.0;
  for (const auto& t : tris) a += 0.5 * (xs[t[1]] - xs[t[0]]).cross(xs[t[2]] - xs[t[0]]).norm();
  return a;
}

// The surface of a union of unit cubes (cells given by their lowest corner), every square
// face split into two triangles, outward facing, points shared.
void voxelSurface(const std::set<std::array<int, 3>>& cells, Points* xs, TriangleList* tris) {
  std::map<std::array<int, 3>, int32_t> id;
  auto point = [&](const std::array<int, 3>& p) {
    const auto it = id.find(p);
    if (it != id.end()) return it->second;
    xs->emplace_back(p[0], p[1], p[2]);
    return id[p] = int32_t(xs->size() - 1);
  };
  for (const auto& c : cells)
    for (int axis = 0; axis < 3; ++axis) {
      const int i = (axis + 1) % 3, j = (axis + 2) % 3;  // (i, j, axis) right-handed
      for (int side = 0; side < 2; ++side) {
        std::array<int, 3> nb = c;
        nb[axis] += side ? 1 : -1;
        if (cells.count(nb)) continue;
        int32_t q[4];
        const int corner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (int k = 0; k < 4; ++k) {
          std::array<int, 3> p = c;
          p[axis] += side;
          p[i] += corner[k][0];
          p[j] += corner[k][1];
          q[k] = point(p);
        }
        if (side == 1) {  // counter-clockwise seen from +axis
          tris->push_back({q[0], q[1], q[2]});
          tris->push_back({q[0], q[2], q[3]});
        } else {
          tris->push_back({q[0], q[2], q[1]});
          tris->push_back({q[0], q[3], q[2]});
        }
      }
    }
}

// Cells of the box [0, nx) x [0, ny) x [0, nz) shifted by (x0, y0, 0).
void addBlock(int x0, int y0, int nx, int ny, int nz, std::set<std::array<int, 3>>* cells) {
  for (int x = 0; x < nx; ++x)
    for (int y = 0; y < ny; ++y)
      for (int z = 0; z < nz; ++z) cells->insert({x0 + x, y0 + y, z});
}

TEST(MeshCleanup, WeldExactJoinsIdenticalPointsAndSignedZeros) {
  const Points xs = {{0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {-0.0, 0, -0.0}, {1, 0, 0}, {1, 0, 1e-300}};
  EXPECT_EQ(weldPoints(xs, 0.0), (std::vector<int32_t>{0, 1, 0, 0, 1, 5}));
  EXPECT_EQ(weldPoints(xs, -1.0), weldPoints(xs, 0.0));  // tol <= 0: exact
}

TEST(MeshCleanup, WeldToleranceJoinsTheEarliestRepresentative) {
  // 1 is within 1 of 0 and joins it; 2 is 1.2 from representative 0 (and 0.6 from the
  // non-representative 1), so it stays; 3 is 0.92 from both 0 and 2: the earliest, 0.
  const Points xs = {{0, 0, 0}, {0.6, 0, 0}, {1.2, 0, 0}, {0.6, 0.7, 0}};
  EXPECT_EQ(weldPoints(xs, 1.0), (std::vector<int32_t>{0, 0, 2, 0}));
  // Across a cell boundary of the hash grid (and across 0): 2e-4 apart at tol 1e-3.
  const Points ys = {{-1e-4, 5.0, -3.0}, {1e-4, 5.0, -3.0}, {2e-3, 5.0, -3.0}};
  EXPECT_EQ(weldPoints(ys, 1e-3), (std::vector<int32_t>{0, 0, 2}));
}

// The rule of weldPoints applied literally (every earlier representative tested), against the
// hash grid on clustered random points: pairs at, just under and just over tol apart along and
// across the grid's cell boundaries, and a large point count (parallel neighbour search).
TEST(MeshCleanup, WeldToleranceMatchesTheRuleOnRandomClusters) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> cell(-40, 40), pick(0, 5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double tol = 1e-3;
  Points xs;
  for (int i = 0; i < 6000; ++i) {
    Eigen::Vector3d c(cell(rng) * 4e-3, cell(rng) * 4e-3, cell(rng) * 4e-3);  // cell corners
    if (!xs.empty() && pick(rng) < 3) c = xs[size_t(rng() % xs.size())];
    Eigen::Vector3d d(u(rng), u(rng), u(rng));
    const double len = std::array<double, 6>{0.0, 0.5, 0.999, 1.0, 1.001, 2.5}[pick(rng)] * tol;
    xs.push_back(c + (d.norm() > 0 ? len * d / d.norm() : d));
  }
  std::vector<int32_t> expected(xs.size());
  for (size_t i = 0; i < xs.size(); ++i) {
    expected[i] = int32_t(i);
    for (size_t j = 0; j < i; ++j) {
      if (expected[j] == int32_t(j) && (xs[j] - xs[i]).squaredNorm() <= tol * tol) {
        expected[i] = int32_t(j);
        break;
      }
    }
  }
  const std::vector<int32_t> rep = weldPoints(xs, tol);
  EXPECT_EQ(rep, expected);
  size_t joined = 0;
  for (size_t i = 0; i < rep.size(); ++i) joined += rep[i] != int32_t(i);
  EXPECT_GT(joined, xs.size() / 10);  // the clusters do weld
}

// The surface of axis-aligned boxes, each face an n x n grid of quads with its own points (so
// box edges and touching boxes only join when welded), faces oriented outward.
void addBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n, Points* xs,
            TriangleList* tris) {
  const Eigen::Vector3d h = hi - lo, x(h.x(), 0, 0), y(0, h.y(), 0), z(0, 0, h.z());
  const std::array<std::array<Eigen::Vector3d, 3>, 6> faces = {{{lo, z, y},
                                                                {lo + x, y, z},
                                                                {lo, x, z},
                                                                {lo + y, z, x},
                                                                {lo, y, x},
                                                                {lo + z, x, y}}};
  for (const auto& [o, e1, e2] : faces) {
    const int32_t base = int32_t(xs->size());
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) xs->push_back(o + (double(i) / n) * e1 + (double(j) / n) * e2);
    auto id = [&](int i, int j) { return base + j * (n + 1) + i; };
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        tris->push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
        tris->push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      }
  }
}

TriangleList mapThrough(const TriangleList& tris, const std::vector<int32_t>& rep) {
  TriangleList out;
  for (const auto& t : tris) out.push_back({rep[t[0]], rep[t[1]], rep[t[2]]});
  return out;
}

// PointWelder::Move and WeldedTriangles::Update (local rounds) against weldPoints,
// dropDegenerateAndCancelling and nonManifoldPoints of the whole moved mesh, over many rounds
// of random moves: points moved onto other points (joining them), off their representatives
// (leaving them) and far away, on boxes that share a face (cancelling pairs) and an edge
// (non-manifold points).
TEST(MeshCleanup, LocalWeldRoundsMatchFullRounds) {
  Points xs;
  TriangleList tris;
  addBox({0, 0, 0}, {1, 1, 1}, 4, &xs, &tris);
  addBox({1, 0, 0}, {2, 1, 1}, 4, &xs, &tris);  // shares the face x = 1
  addBox({0, 1, 1}, {1, 2, 2}, 3, &xs, &tris);  // shares the edge y = 1, z = 1
  const double tol = 1e-3;
  PointWelder welder(xs, tol);
  WeldedTriangles welded(tris, welder.rep());
  ASSERT_EQ(welder.rep(), weldPoints(xs, tol));
  {
    const TriangleList kept = dropDegenerateAndCancelling(mapThrough(tris, welder.rep()));
    ASSERT_EQ(welded.Kept(welder.rep()), kept);
    ASSERT_EQ(welded.bad(), nonManifoldPoints(kept, xs.size()));
  }
  std::mt19937 rng(11);
  std::uniform_int_distribution<size_t> anyPoint(0, xs.size() - 1);
  std::uniform_int_distribution<int> count(1, 6), kind(0, 2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Points cur = xs;
  size_t changedTotal = 0, badRounds = 0, oldBadSum = 0;
  for (int round = 0; round < 200; ++round) {
    std::vector<int32_t> ids;
    Points to;
    const int k = count(rng);
    for (int m = 0; m < k; ++m) {
      const int32_t i = int32_t(anyPoint(rng));
      if (std::find(ids.begin(), ids.end(), i) != ids.end()) continue;
      const Eigen::Vector3d d(u(rng), u(rng), u(rng));
      Eigen::Vector3d x;
      switch (kind(rng)) {
        case 0: x = cur[anyPoint(rng)] + 0.4 * tol * d; break;  // onto another point
        case 1: x = cur[i] + 1.2 * tol * d; break;              // just off
        default: x = cur[i] + 0.1 * d; break;                   // far
      }
      ids.push_back(i);
      to.push_back(x);
    }
    const std::vector<int32_t> before = welder.rep();
    std::vector<int32_t> oldRep;
    const std::vector<int32_t> changed = welder.Move(ids, to, &oldRep);
    for (size_t m = 0; m < ids.size(); ++m) cur[ids[m]] = to[m];
    for (int32_t i = 0; i < int32_t(xs.size()); ++i) EXPECT_EQ(welder.Position(i), cur[i]);
    const std::vector<int32_t> full = weldPoints(cur, tol);
    ASSERT_EQ(welder.rep(), full) << "round " << round;
    std::vector<int32_t> diff, diffOld;
    for (size_t i = 0; i < full.size(); ++i) {
      if (full[i] != before[i]) {
        diff.push_back(int32_t(i));
        diffOld.push_back(before[i]);
      }
    }
    ASSERT_EQ(changed, diff);
    ASSERT_EQ(oldRep, diffOld);
    changedTotal += changed.size();
    welded.Update(welder.rep(), changed, oldRep);
    const TriangleList kept = dropDegenerateAndCancelling(mapThrough(tris, full));
    ASSERT_EQ(welded.Kept(full), kept) << "round " << round;
    const std::vector<uint8_t> bad = nonManifoldPoints(kept, xs.size());
    ASSERT_EQ(welded.bad(), bad) << "round " << round;
    const size_t nbad = size_t(std::count(bad.begin(), bad.end(), 1));
    badRounds += nbad > 0;
    oldBadSum += nbad;
  }
  EXPECT_GT(changedTotal, 100u);  // the moves do change representatives
  EXPECT_GT(badRounds, 100u);     // and the meshes are non-manifold
  EXPECT_GT(oldBadSum, 0u);
}

TEST(MeshCleanup, DropsRepeatedIndicesAndCancellingPairs) {
  // (0,1,2) and (1,2,0) are the same oriented triangle, (2,1,0) its reverse: the first
  // positive and the first negative cancel, the second positive stays.
  const TriangleList in = {{0, 1, 2}, {2, 1, 0}, {1, 2, 0}, {0, 0, 3}, {3, 4, 5}, {4, 4, 4}};
  EXPECT_EQ(dropDegenerateAndCancelling(in), (TriangleList{{1, 2, 0}, {3, 4, 5}}));
  // A box with a zero-volume fin glued to it (a triangle and its reverse) is the box again.
  const TriMesh box = testing::makeBox(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 2, 3));
  TriangleList finned = box.triangles;
  finned.insert(finned.begin() + 5, {0, 7, 3});
  finned.push_back({0, 3, 7});
  EXPECT_FALSE(closedAndOriented(finned));
  const TriangleList clean = dropDegenerateAndCancelling(finned);
  EXPECT_EQ(clean, box.triangles);
  EXPECT_TRUE(closedAndOriented(clean));
}

TEST(MeshCleanup, NonManifoldPoints) {
  // A closed box: nothing.
  const TriMesh box = testing::makeBox(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(nonManifoldPoints(box.triangles, 8), std::vector<uint8_t>(8, 0));
  // Three triangles on edge 0-1: its two ends.
  EXPECT_EQ(nonManifoldPoints({{0, 1, 2}, {1, 0, 3}, {0, 1, 4}}, 5),
            (std::vector<uint8_t>{1, 1, 0, 0, 0}));
  // Two closed tetrahedra sharing point 0 only: two fans at 0 (a pinch), one fan elsewhere.
  const TriangleList bowtie = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3},
                               {0, 5, 4}, {0, 4, 6}, {0, 6, 5}, {4, 5, 6}};
  EXPECT_EQ(nonManifoldPoints(bowtie, 7), (std::vector<uint8_t>{1, 0, 0, 0, 0, 0, 0}));
  // Two triangles on an edge (an open strip): points with fewer than three triangles are not
  // tested for fans.
  EXPECT_EQ(nonManifoldPoints({{0, 1, 2}, {2, 1, 3}}, 4), std::vector<uint8_t>(4, 0));
}

TEST(MeshCleanup, RepairCapsSealsATJunction) {
  // Unit box (makeBox numbering, corner c at (c&1, c&2, c&4)). The y = 0 face triangle
  // (0, 1, 5) is split at point 8 = midpoint of edge 0-1 into (0, 8, 5), (8, 1, 5); the crack
  // between them and the z = 0 face triangle (0, 3, 1) is filled by the zero-area cap (0, 1, 8).
  TriMesh box = testing::makeBox(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1));
  Points xs = box.vertices;
  xs.emplace_back(0.5, 0.0, 0.0);
  TriangleList tris;
  for (const auto& t : box.triangles) {
    if (t == std::array<int32_t, 3>{0, 1, 5}) {
      tris.push_back({0, 8, 5});
      tris.push_back({8, 1, 5});
    } else {
      tris.push_back(t);
    }
  }
  tris.push_back({0, 1, 8});
  ASSERT_TRUE(closedAndOriented(tris));
  EXPECT_EQ(repairCaps(xs, &tris), 1u);
  // The cap and (0, 3, 1) become (1, 8, 3) and (8, 0, 3), appended.
  TriangleList want;
  for (const auto& t : box.triangles) {
    if (t == std::array<int32_t, 3>{0, 1, 5}) {
      want.push_back({0, 8, 5});
      want.push_back({8, 1, 5});
    } else if (t != std::array<int32_t, 3>{0, 3, 1}) {
      want.push_back(t);
    }
  }
  want.push_back({1, 8, 3});
  want.push_back({8, 0, 3});
  EXPECT_EQ(tris, want);
  EXPECT_TRUE(closedAndOriented(tris));
  EXPECT_NEAR(signedVolume(xs, tris), 1.0, 1e-12);
  EXPECT_NEAR(area(xs, tris), 6.0, 1e-12);
  for (const auto& t : tris) {  // no zero-area triangle left
    EXPECT_GT((xs[t[1]] - xs[t[0]]).cross(xs[t[2]] - xs[t[0]]).norm(), 0.1);
  }
  EXPECT_EQ(repairCaps(xs, &tris), 0u);  // nothing left to do
}

TEST(MeshCleanup, SimplifyPlanarBoxBecomesTwelveTriangles) {
  for (int k : {1, 2, 3, 5}) {
    std::set<std::array<int, 3>> cells;
    addBlock(0, 0, k, k, k, &cells);
    Points xs;
    TriangleList tris;
    voxelSurface(cells, &xs, &tris);
    ASSERT_EQ(xs.size(), size_t(6 * k * k + 2));
    ASSERT_EQ(tris.size(), size_t(12 * k * k));
    ASSERT_TRUE(closedAndOriented(tris));
    const double k3 = double(k) * k * k, k2 = double(k) * k;
    ASSERT_NEAR(signedVolume(xs, tris), k3, 1e-9);
    EXPECT_EQ(simplifyPlanar(xs, &tris), size_t(6 * k * k - 6)) << k;
    EXPECT_EQ(tris.size(), 12u) << k;
    EXPECT_TRUE(closedAndOriented(tris)) << k;
    EXPECT_NEAR(signedVolume(xs, tris), k3, 1e-9 * k3) << k;  // the surface did not move
    EXPECT_NEAR(area(xs, tris), 6.0 * k2, 1e-9 * k2) << k;
    std::set<int32_t> used;
    for (const auto& t : tris) used.insert(t.begin(), t.end());
    EXPECT_EQ(used.size(), 8u) << k;
    for (int32_t p : used) {  // only corners are left
      for (int a = 0; a < 3; ++a) EXPECT_TRUE(xs[p][a] == 0.0 || xs[p][a] == k) << k;
    }
  }
}

TEST(MeshCleanup, SimplifyPlanarKeepsTheCornersOfAnLPrism) {
  // L-shaped prism of height k: [0,2k]x[0,k] plus [0,k]x[k,2k], z in [0,k]. Its 12 corners
  // (6 per L, one of them concave) must stay, every other point can go; the surface keeps its
  // volume 3 k^3 and area 2 (3 k^2) + 8k k.
  for (int k : {2, 3}) {
    std::set<std::array<int, 3>> cells;
    addBlock(0, 0, 2 * k, k, k, &cells);
    addBlock(0, k, k, k, k, &cells);
    Points xs;
    TriangleList tris;
    voxelSurface(cells, &xs, &tris);
    ASSERT_TRUE(closedAndOriented(tris));
    const double k3 = double(k) * k * k, k2 = double(k) * k;
    simplifyPlanar(xs, &tris);
    EXPECT_TRUE(closedAndOriented(tris)) << k;
    EXPECT_NEAR(signedVolume(xs, tris), 3.0 * k3, 1e-9 * k3) << k;
    EXPECT_NEAR(area(xs, tris), 14.0 * k2, 1e-9 * k2) << k;
    const std::set<std::array<int, 2>> lCorners = {{0, 0}, {2 * k, 0}, {2 * k, k},
                                                   {k, k},  {k, 2 * k}, {0, 2 * k}};
    std::set<int32_t> used;
    for (const auto& t : tris) used.insert(t.begin(), t.end());
    std::set<std::array<int, 3>> left;
    for (int32_t p : used) left.insert({int(xs[p].x()), int(xs[p].y()), int(xs[p].z())});
    std::set<std::array<int, 3>> want;
    for (const auto& c : lCorners) {
      want.insert({c[0], c[1], 0});
      want.insert({c[0], c[1], k});
    }
    EXPECT_EQ(left, want) << k;
    // Two L faces of 4 triangles, six rectangles of 2.
    EXPECT_EQ(tris.size(), 20u) << k;
  }
}

TEST(MeshCleanup, SimplifyPlanarLeavesNonAxisPlanesAlone) {
  // An octahedron: no face lies in an axis-aligned plane, so no point may move.
  const Points xs = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const TriangleList octa = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                             {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  ASSERT_TRUE(closedAndOriented(octa));
  TriangleList tris = octa;
  EXPECT_EQ(simplifyPlanar(xs, &tris), 0u);
  EXPECT_EQ(tris, octa);
}

TEST(MeshCleanup, CompactPointsNumbersByFirstUse) {
  TriangleList tris = {{5, 2, 7}, {2, 7, 9}, {9, 7, 0}};
  EXPECT_EQ(compactPoints(&tris, 10), (std::vector<int32_t>{5, 2, 7, 9, 0}));
  EXPECT_EQ(tris, (TriangleList{{0, 1, 2}, {1, 2, 3}, {3, 2, 4}}));
}

}  // namespace
}  // namespace sfcarve
