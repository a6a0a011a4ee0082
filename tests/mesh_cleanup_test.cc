// Mesh clean-up operations on small hand-made meshes whose answers are known by construction.
#include "sfcarve/geometry/mesh_cleanup.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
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

namespace sfcarve {
namespace {

// Parity of the permutation that sorts t: +1 even (a rotation of the ascending order), -1 odd.
int parity(const std::array<int32_t, 3>& t) {
  int inv = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) inv += t[i] > t[j];
  return inv % 2 == 0 ? 1 : -1;
}

// Random triangle lists over a few points: many repeated, reversed and degenerate triangles.
TriangleList randomTriangles(std::mt19937* rng, int points, int count, bool degenerate) {
  std::uniform_int_distribution<int32_t> pick(0, points - 1);
  TriangleList tris;
  while (int(tris.size()) < count) {
    std::array<int32_t, 3> t = {pick(*rng), pick(*rng), pick(*rng)};
    if (!degenerate && (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])) continue;
    tris.push_back(t);
    if ((*rng)() % 3 == 0) tris.push_back({t[2], t[1], t[0]});  // its reverse
    if ((*rng)() % 5 == 0) tris.push_back({t[1], t[2], t[0]});  // the same, rotated
  }
  return tris;
}

TEST(MeshCleanup, DropDegenerateAndCancellingMatchesTheRuleOnRandomLists) {
  std::mt19937 rng(7);
  for (int round = 0; round < 300; ++round) {
    const int points = 3 + int(rng() % 40);
    const TriangleList in = randomTriangles(&rng, points, 1 + int(rng() % 200), round % 2);
    // The rule: per set of three points, the k-th triangle of one orientation cancels the k-th
    // of the other (input order); triangles with a repeated point go.
    std::map<std::array<int32_t, 3>, std::pair<std::vector<size_t>, std::vector<size_t>>> groups;
    std::vector<bool> keep(in.size(), true);
    for (size_t f = 0; f < in.size(); ++f) {
      std::array<int32_t, 3> s = in[f];
      if (s[0] == s[1] || s[1] == s[2] || s[2] == s[0]) {
        keep[f] = false;
        continue;
      }
      std::sort(s.begin(), s.end());
      auto& g = groups[s];
      (parity(in[f]) > 0 ? g.first : g.second).push_back(f);
    }
    for (const auto& [key, g] : groups) {
      for (size_t k = 0; k < std::min(g.first.size(), g.second.size()); ++k) {
        keep[g.first[k]] = keep[g.second[k]] = false;
      }
    }
    TriangleList expected;
    for (size_t f = 0; f < in.size(); ++f)
      if (keep[f]) expected.push_back(in[f]);
    ASSERT_EQ(dropDegenerateAndCancelling(in), expected) << round;
  }
}

TEST(MeshCleanup, NonManifoldPointsMatchTheRuleOnRandomLists) {
  std::mt19937 rng(11);
  for (int round = 0; round < 300; ++round) {
    const int points = 3 + int(rng() % 30);
    TriangleList in = randomTriangles(&rng, points, 1 + int(rng() % 60), round % 3 == 0);
    if (round % 2) in = dropDegenerateAndCancelling(in);  // the form the void mesher tests
    // Edges counted over all triangles (a repeated point gives edges like (a, a)).
    std::map<std::pair<int32_t, int32_t>, int> uses;
    for (const auto& t : in)
      for (int e = 0; e < 3; ++e) {
        const int32_t a = t[e], b = t[(e + 1) % 3];
        ++uses[{std::min(a, b), std::max(a, b)}];
      }
    std::vector<uint8_t> expected(size_t(points) + 2, 0);  // two points without triangles
    for (const auto& [e, n] : uses) {
      if (n > 2) expected[e.first] = expected[e.second] = 1;
    }
    for (int32_t u = 0; u < points; ++u) {
      if (expected[u]) continue;
      // One fan: (u, a, b) at u's first corner in each triangle (one entry per corner of u).
      std::vector<std::pair<int32_t, int32_t>> ab;
      for (const auto& t : in)
        for (int k = 0; k < 3; ++k) {
          if (t[k] != u) continue;
          int first = 0;
          while (t[first] != u) ++first;
          ab.emplace_back(t[(first + 1) % 3], t[(first + 2) % 3]);
        }
      if (ab.size() < 3) continue;
      std::map<int32_t, int32_t> next;
      bool ok = true;
      for (const auto& [a, b] : ab) ok = ok && next.emplace(a, b).second;
      if (ok) {
        int32_t v = ab[0].first;
        size_t steps = 0;
        do {
          const auto it = next.find(v);
          if (it == next.end()) break;
          v = it->second;
          ++steps;
        } while (v != ab[0].first && steps <= ab.size());
        ok = steps == ab.size() && v == ab[0].first;
      }
      expected[u] = !ok;
    }
    ASSERT_EQ(nonManifoldPoints(in, size_t(points) + 2), expected) << round;
  }
}

// simplifyPlanar's rule written out plainly (the conditions checked in the order of the
// header, common neighbours from sets; triangle lists of points kept like std::vector lists
// with the same appends and erases): the reference for the implementation's shortcuts.
size_t referenceSimplify(const Points& xs, TriangleList* tris, double tol) {
  TriangleList& t = *tris;
  std::vector<std::vector<int32_t>> inc(xs.size());
  for (size_t f = 0; f < t.size(); ++f)
    for (int k = 0; k < 3; ++k) inc[t[f][k]].push_back(int32_t(f));
  std::vector<bool> alive(t.size(), true);
  auto axisOf = [&](const std::array<int32_t, 3>& f) {
    for (int ax = 0; ax < 3; ++ax)
      if (std::abs(xs[f[0]][ax] - xs[f[1]][ax]) <= tol &&
          std::abs(xs[f[0]][ax] - xs[f[2]][ax]) <= tol)
        return ax;
    return -1;
  };
  auto area2 = [&](const std::array<int32_t, 3>& f, int ax) {
    const int i = (ax + 1) % 3, j = (ax + 2) % 3;
    const Eigen::Vector3d &a = xs[f[0]], &b = xs[f[1]], &c = xs[f[2]];
    return (b[i] - a[i]) * (c[j] - a[j]) - (b[j] - a[j]) * (c[i] - a[i]);
  };
  std::vector<int> axis0(t.size()), sign0(t.size());  // of the input triangles
  for (size_t f = 0; f < t.size(); ++f) {
    axis0[f] = axisOf(t[f]);
    sign0[f] = axis0[f] < 0 ? 0 : (area2(t[f], axis0[f]) > 0 ? 1 : -1);
  }
  auto neighbours = [&](int32_t v) {
    std::set<int32_t> s;
    for (int32_t f : inc[v])
      for (int32_t p : t[f])
        if (p != v) s.insert(p);
    return s;
  };
  size_t collapses = 0;
  for (int pass = 0; pass < 16; ++pass) {
    const size_t before = collapses;
    for (int32_t u = 0; u < int32_t(xs.size()); ++u) {
      const std::vector<int32_t> fu = inc[u];
      if (fu.size() < 3) continue;
      int sgn[3] = {0, 0, 0};
      bool ok = true;
      for (int32_t f : fu) {
        const int ax = axis0[f];
        if (ax < 0 || (sgn[ax] != 0 && sgn[ax] != sign0[f])) ok = false;
        if (ax >= 0) sgn[ax] = sign0[f];
      }
      if (!ok || (sgn[0] != 0) + (sgn[1] != 0) + (sgn[2] != 0) > 2) continue;
      std::map<int32_t, int32_t> next;  // (u, a, b): a -> b
      for (int32_t f : fu) {
        int k = 0;
        while (t[f][k] != u) ++k;
        ok = ok && next.emplace(t[f][(k + 1) % 3], t[f][(k + 2) % 3]).second;
      }
      if (!ok) continue;
      std::vector<int32_t> cycle;  // fan order from the first triangle's a
      int k0 = 0;
      while (t[fu[0]][k0] != u) ++k0;
      int32_t v = t[fu[0]][(k0 + 1) % 3];
      for (size_t s = 0; s < fu.size() && next.count(v); ++s) {
        cycle.push_back(v);
        v = next[v];
      }
      if (cycle.size() != fu.size() || v != cycle[0]) continue;
      const std::set<int32_t> nu = neighbours(u);
      int32_t bestW = -1;
      double bestQ = 1e-3;
      const size_t m = cycle.size();
      for (size_t ci = 0; ci < m; ++ci) {
        const int32_t w = cycle[ci];
        bool inPlanes = true;
        for (int ax = 0; ax < 3; ++ax)
          if (sgn[ax] != 0 && std::abs(xs[w][ax] - xs[u][ax]) > tol) inPlanes = false;
        if (!inPlanes) continue;
        const int32_t l = cycle[(ci + m - 1) % m], r = cycle[(ci + 1) % m];
        if (l == r) continue;
        std::set<int32_t> common;
        for (int32_t p : neighbours(w))
          if (nu.count(p)) common.insert(p);
        if (common != std::set<int32_t>{l, r}) continue;
        if (inc[l].size() <= 3 || inc[r].size() <= 3) continue;
        double q = std::numeric_limits<double>::infinity();
        for (int32_t f : fu) {
          std::array<int32_t, 3> nt = t[f];
          if (std::count(nt.begin(), nt.end(), w)) continue;
          for (auto& p : nt)
            if (p == u) p = w;
          const double a2 = area2(nt, axis0[f]);
          if ((a2 > 0 ? 1 : -1) != sign0[f] || a2 == 0.0) {
            q = 0.0;
            break;
          }
          const double ab = (xs[nt[1]] - xs[nt[0]]).norm(), bc = (xs[nt[2]] - xs[nt[1]]).norm(),
                       ca = (xs[nt[0]] - xs[nt[2]]).norm();
          const double mx = std::max({ab * ca, ab * bc, bc * ca});
          q = std::min(q, mx > 0.0 ? std::abs(a2) / mx : 0.0);
        }
        if (q > bestQ) {
          bestQ = q;
          bestW = w;
        }
      }
      if (bestW < 0) continue;
      std::vector<int32_t> moved;
      for (int32_t f : fu) {
        if (std::count(t[f].begin(), t[f].end(), bestW)) {
          alive[f] = false;
          for (int32_t p : t[f])
            if (p != u) inc[p].erase(std::find(inc[p].begin(), inc[p].end(), f));
        } else {
          for (auto& p : t[f])
            if (p == u) p = bestW;
          moved.push_back(f);
        }
      }
      inc[u].clear();
      inc[bestW].insert(inc[bestW].end(), moved.begin(), moved.end());
      ++collapses;
    }
    if (collapses == before) break;
  }
  TriangleList out;
  for (size_t f = 0; f < t.size(); ++f)
    if (alive[f]) out.push_back(t[f]);
  t = out;
  return collapses;
}

TEST(MeshCleanup, SimplifyPlanarMatchesTheRuleOnRandomVoxelSurfaces) {
  std::mt19937 rng(5);
  size_t total = 0;
  for (int round = 0; round < 150; ++round) {
    // Blobs of random density, and thin columns and slabs (where the link condition and the
    // neighbour counts decide).
    std::set<std::array<int, 3>> cells;
    const int n = 2 + int(rng() % 4), keep = 1 + int(rng() % 3);
    for (int x = 0; x < n; ++x)
      for (int y = 0; y < n; ++y)
        for (int z = 0; z < 3; ++z)
          if (int(rng() % 4) < keep) cells.insert({x, y, z});
    if (round % 3 == 1) addBlock(n + 1, 0, 1, 1, 2 + int(rng() % 4), &cells);
    if (round % 3 == 2) addBlock(0, n + 1, 1 + int(rng() % 3), 2 + int(rng() % 3), 1, &cells);
    Points xs0;
    TriangleList tris0;
    voxelSurface(cells, &xs0, &tris0);
    // Random point numbering, triangle order and first corners: other visiting orders, fans
    // and ties.
    std::vector<int32_t> perm(xs0.size());
    for (size_t i = 0; i < perm.size(); ++i) perm[i] = int32_t(i);
    std::shuffle(perm.begin(), perm.end(), rng);
    Points xs(xs0.size());
    for (size_t i = 0; i < perm.size(); ++i) xs[perm[i]] = xs0[i];
    TriangleList tris;
    for (const auto& t : tris0) {
      std::array<int32_t, 3> p = {perm[t[0]], perm[t[1]], perm[t[2]]};
      std::rotate(p.begin(), p.begin() + rng() % 3, p.end());
      tris.push_back(p);
    }
    std::shuffle(tris.begin(), tris.end(), rng);
    TriangleList expected = tris;
    const size_t want = referenceSimplify(xs, &expected, 1e-7);
    EXPECT_EQ(simplifyPlanar(xs, &tris), want) << round;
    EXPECT_EQ(tris, expected) << round;
    total += want;
  }
  EXPECT_GT(total, 1000u);  // the meshes do collapse
}

}  // namespace
}  // namespace sfcarve
