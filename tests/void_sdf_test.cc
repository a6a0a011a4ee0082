// The void SDF on one or two cells whose boxes, distances and crossings are known by hand
// (index space: x = N u; samples at x = v + 1/2).
#include "sfcarve/voids/void_sdf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <utility>

namespace sfcarve {
namespace {

std::shared_ptr<CellGrid> makeGrid(const std::vector<Ijk>& cells) {
  auto g = std::make_shared<CellGrid>();
  g->geom = LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(3.0, -1.0, 5.0));
  g->cells = cells;
  g->rebuildLookup();
  return g;
}

// Both cells of a pair along x with the face between them opened (offset 0 on both sides).
Structure openPair(double tau) {
  Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0), Ijk(1, 0, 0)}), tau);
  s.off[0][1] = 0.0;
  s.off[1][0] = 0.0;
  return s;
}

// The union SDF at index-space x over everything near the cell of x.
double sdfAt(const VoidContext& ctx, const Eigen::Vector3d& x) {
  std::vector<IndexBox> boxes, walls;
  const Ijk c(floorDiv(int(std::floor(x.x())), ctx.n), floorDiv(int(std::floor(x.y())), ctx.n),
              floorDiv(int(std::floor(x.z())), ctx.n));
  if (!ctx.gather(c, -1, &boxes, &walls)) return std::numeric_limits<double>::infinity();
  const double p[3] = {x.x(), x.y(), x.z()};
  return VoidContext::sdf(p, boxes, walls);
}

TEST(VoidSdf, FloorDivRoundsDown) {
  EXPECT_EQ(floorDiv(7, 4), 1);
  EXPECT_EQ(floorDiv(8, 4), 2);
  EXPECT_EQ(floorDiv(0, 4), 0);
  EXPECT_EQ(floorDiv(-1, 4), -1);
  EXPECT_EQ(floorDiv(-4, 4), -1);
  EXPECT_EQ(floorDiv(-5, 4), -2);
}

TEST(VoidSdf, ContextBoxesAreCellBoxesTimesN) {
  Structure s = Structure::uniform(makeGrid({Ijk(2, -1, 3), Ijk(3, -1, 3)}), 0.5);
  s.off[0] = {0.1, 0.2, 0.25, 0.3, 0.0, 0.45};  // cell (2,-1,3) hollow
  const VoidContext ctx = makeVoidContext(s, 4, 3.0);
  EXPECT_EQ(ctx.n, 4);
  EXPECT_EQ(ctx.ring, 1);  // ceil(3 / 4)
  EXPECT_EQ(makeVoidContext(s, 2, 3.0).ring, 2);
  ASSERT_EQ(ctx.hollow.size(), 2u);
  EXPECT_EQ(ctx.hollow[0], 1);
  EXPECT_EQ(ctx.hollow[1], 0);  // solid
  EXPECT_EQ(ctx.colour, (std::vector<int32_t>{-1, -1}));
  const double lo[3] = {4 * 2.1, 4 * -0.75, 4 * 3.0}, hi[3] = {4 * 2.8, 4 * -0.3, 4 * 3.55};
  for (int a = 0; a < 3; ++a) {
    EXPECT_DOUBLE_EQ(ctx.box[0].lo[a], lo[a]) << a;
    EXPECT_DOUBLE_EQ(ctx.box[0].hi[a], hi[a]) << a;
  }
}

TEST(VoidSdf, BoxMomentsOfTwoCells) {
  // Cell (0,0,0) box [0.2, 0.8]^3, cell (1,0,0) box [1.1, 1.5] x [0.2, 0.8]^2 (lattice units).
  Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0), Ijk(1, 0, 0)}), 0.2);
  s.off[1][0] = 0.1;
  s.off[1][1] = 0.5;
  const LatticeGeometry& g = s.grid->geom;
  const double det = std::abs(g.det()), v0 = det * 0.216, v1 = det * 0.4 * 0.36;
  const Moments m = voidBoxMoments(s);
  EXPECT_NEAR(m.v, v0 + v1, 1e-12);
  // Centroid: volume-weighted box centres, mapped to the world (affine).
  const Eigen::Vector3d c = (v0 * g.toWorld(Eigen::Vector3d(0.5, 0.5, 0.5)) +
                             v1 * g.toWorld(Eigen::Vector3d(1.3, 0.5, 0.5))) / (v0 + v1);
  EXPECT_LT((m.centreOfMass() - c).norm(), 1e-12);
  // Solid cells contribute nothing.
  EXPECT_EQ(voidBoxMoments(Structure::uniform(s.grid, 0.5)).v, 0.0);
}

TEST(VoidSdf, ExactDistancesToOneBox) {
  // Box [0.8, 3.2]^3 (tau 0.2, N 4).
  const Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.2);
  const VoidContext ctx = makeVoidContext(s, 4, 3);
  EXPECT_NEAR(sdfAt(ctx, {2.0, 2.0, 2.0}), -1.2, 1e-12);   // centre: 1.2 to every face
  EXPECT_NEAR(sdfAt(ctx, {1.0, 2.0, 2.5}), -0.2, 1e-12);   // 0.2 from the x = 0.8 face
  EXPECT_NEAR(sdfAt(ctx, {0.0, 2.0, 2.0}), 0.8, 1e-12);
  EXPECT_NEAR(sdfAt(ctx, {4.5, 2.0, 2.0}), 1.3, 1e-12);    // in the next (absent) cell
  EXPECT_NEAR(sdfAt(ctx, {3.5, 3.6, 2.0}), 0.5, 1e-12);    // edge: sqrt(0.3^2 + 0.4^2)
  EXPECT_NEAR(sdfAt(ctx, {0.0, 0.0, 0.0}), std::sqrt(3 * 0.64), 1e-12);  // corner
}

TEST(VoidSdf, OpenFaceIsInterior) {
  // Union [0.8, 7.2] x [0.8, 3.2]^2: at the shared face x = 4 the distance is to the y and z
  // walls (1.2 at the centre line), not 0 as min() over the two box SDFs would give.
  const Structure s = openPair(0.2);
  const VoidContext ctx = makeVoidContext(s, 4, 3.0);
  EXPECT_NEAR(sdfAt(ctx, {4.0, 2.0, 2.0}), -1.2, 1e-12);
  EXPECT_NEAR(sdfAt(ctx, {3.9, 2.0, 2.0}), -1.2, 1e-12);
  EXPECT_NEAR(sdfAt(ctx, {4.0, 1.0, 2.0}), -0.2, 1e-12);
  EXPECT_NEAR(sdfAt(ctx, {7.0, 2.0, 2.0}), -0.2, 1e-12);
  EXPECT_NEAR(sdfAt(ctx, {8.0, 2.0, 2.0}), 0.8, 1e-12);
}

TEST(VoidSdf, InsideSampleAndCrossings) {
  const Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.2);
  const VoidContext ctx = makeVoidContext(s, 4, 3);
  const int v0[3] = {0, 1, 1}, v1[3] = {1, 1, 1}, v3[3] = {3, 1, 1}, v2[3] = {2, 2, 2};
  EXPECT_FALSE(insideSample(ctx, -1, v0));  // x = 0.5 < 0.8
  EXPECT_TRUE(insideSample(ctx, -1, v1));   // 1.5
  EXPECT_TRUE(insideSample(ctx, -1, v2));   // 2.5
  EXPECT_FALSE(insideSample(ctx, -1, v3));  // 3.5 > 3.2
  EXPECT_FALSE(insideSample(ctx, 0, v1));   // colour filter: the cell has colour -1
  EXPECT_DOUBLE_EQ(edgeCrossing(ctx, -1, v1, 0, -1), 0.8);  // 1.5 -> 0.5 leaves at 0.8
  EXPECT_DOUBLE_EQ(edgeCrossing(ctx, -1, v2, 0, +1), 3.2);  // 2.5 -> 3.5 leaves at 3.2
  EXPECT_DOUBLE_EQ(edgeCrossing(ctx, -1, v2, 2, +1), 3.2);
}

TEST(VoidSdf, CrossingThroughAnOpenFaceWithAStep) {
  // N = 8, cells (0,0,0) and (1,0,0) opened along x; cell 1 is narrower in y: y in
  // [0.35, 0.65] (index [2.8, 5.2]) against [0.2, 0.8] ([1.6, 6.4]) for cell 0.
  Structure s = openPair(0.2);
  s.off[1][2] = s.off[1][3] = 0.35;
  const VoidContext ctx = makeVoidContext(s, 8, 3.0);
  // Sample row y = 2.5, z = 2.5: inside cell 0's box, outside cell 1's. Leaving cell 0 at
  // x = 8 (its box reaches the boundary, the neighbour's box does not cover the row): the
  // crossing is the uncovered part of the opened face, on the cell boundary.
  const int a[3] = {7, 2, 2};
  ASSERT_TRUE(insideSample(ctx, -1, a));
  EXPECT_DOUBLE_EQ(edgeCrossing(ctx, -1, a, 0, +1), 8.0);
  // Row y = 3.5: covered by both boxes; it leaves the union at cell 1's far face 16 - 1.6.
  const int b[3] = {13, 3, 3};
  ASSERT_TRUE(insideSample(ctx, -1, b));
  EXPECT_DOUBLE_EQ(edgeCrossing(ctx, -1, b, 0, +1), 14.4);
  // Backwards from cell 1 into cell 0 along the covered row: cell 0's far face 1.6 is beyond
  // the edge 8.5 -> 7.5, which lies inside the union: the crossing is clamped to the edge end.
  const int c[3] = {8, 3, 3};
  EXPECT_DOUBLE_EQ(edgeCrossing(ctx, -1, c, 0, -1), 7.5);
}

TEST(VoidSdf, SnapRestoresACornerExactly) {
  // Box [1.2, 2.8]^3 (tau 0.3, N 4). A mesher vertex near the lower corner.
  const Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.3);
  const VoidContext ctx = makeVoidContext(s, 4, 3);
  const Eigen::Vector3d x(1.4, 1.35, 1.45);
  // Per voxel: voxel 0 (samples 0.5, 1.5 on each axis) sees the three planes at 1.2.
  SnapInfo one;
  EXPECT_EQ(snapVertex(ctx, -1, x, 1, &one), Eigen::Vector3d(1.2, 1.2, 1.2));
  EXPECT_EQ(one.d, 1);
  EXPECT_FALSE(one.step);
  // Blocks of 8 and 4 from the origin have all corners outside; the block of 2 (samples 0.5,
  // 1.5, 2.5) has the inside corner (2.5, 2.5, 2.5): same planes, block size 2.
  SnapInfo two;
  EXPECT_EQ(snapVertex(ctx, -1, x, 8, &two), Eigen::Vector3d(1.2, 1.2, 1.2));
  EXPECT_EQ(two.d, 2);
  EXPECT_EQ(two.base[0], 0);
  EXPECT_FALSE(two.step);
  // Far from the box: no crossing anywhere, the point is kept and not marked.
  SnapInfo none;
  const Eigen::Vector3d far(20.3, 20.2, 20.1);
  EXPECT_EQ(snapVertex(ctx, -1, far, 8, &none), far);
  EXPECT_EQ(none.d, 0);
}

TEST(VoidSdf, SnapAtAStepAveragesTheTwoPlanes) {
  // N = 4, cells opened along x; cell 1's floor is higher: z in [1.8, 3.2] against [0.8, 3.2].
  Structure s = openPair(0.2);
  s.off[1][4] = 0.45;
  const VoidContext ctx = makeVoidContext(s, 4, 3.0);
  // Block of 2 at voxels x 2..4, y 0..2, z 0..2 (samples 2.5..4.5, 0.5..2.5, 0.5..2.5). Along
  // z: 4 edges cross at the floor 0.8 of cell 0 (x 2.5, 3.5), 2 at the floor 1.8 of cell 1
  // (x 4.5): the mean 6.8 / 6, a step. Along x: the uncovered strip of the open face at
  // x = 4 (z 1.5 lies below cell 1's floor). Along y: the wall y = 0.8 of both cells.
  SnapInfo info;
  const Eigen::Vector3d y = snapVertex(ctx, -1, Eigen::Vector3d(4.0, 1.0, 1.5), 2, &info);
  EXPECT_EQ(info.d, 2);
  EXPECT_EQ(info.base[0], 2);
  EXPECT_EQ(info.base[1], 0);
  EXPECT_EQ(info.base[2], 0);
  EXPECT_TRUE(info.step);
  EXPECT_DOUBLE_EQ(y.x(), 4.0);
  EXPECT_DOUBLE_EQ(y.y(), 0.8);
  EXPECT_NEAR(y.z(), 6.8 / 6.0, 1e-12);
}

TEST(VoidSdf, SurfaceDistance) {
  const Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.2);
  const VoidContext ctx = makeVoidContext(s, 4, 3);
  std::vector<IndexBox> boxes, walls;
  EXPECT_NEAR(voidSurfaceDistance(ctx, -1, {2.0, 2.0, 2.0}, &boxes, &walls), 1.2, 1e-12);
  EXPECT_NEAR(voidSurfaceDistance(ctx, -1, {0.5, 2.0, 2.0}, &boxes, &walls), 0.3, 1e-12);
  EXPECT_EQ(voidSurfaceDistance(ctx, -1, {20.0, 2.0, 2.0}, &boxes, &walls),
            std::numeric_limits<double>::infinity());  // no box near
}

TEST(VoidSdf, FillSamplesTheUnionSdf) {
  const double tau = 0.2;
  const Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), tau);
  const VoidContext ctx = makeVoidContext(s, 4, 3);
  const openvdb::FloatGrid::Ptr g = fillVoidGrid(ctx, -1);
  EXPECT_EQ(g->getGridClass(), openvdb::GRID_LEVEL_SET);  // for volumeToMesh's orientation
  EXPECT_FLOAT_EQ(g->background(), 3.0f);
  EXPECT_TRUE(g->transform().isIdentity());  // index space
  // Box [0.8, 3.2]^3; sample v sits at x = v + 1/2: (1,1,1) at 1.5 is 0.7 deep, (2,1,1) too,
  // (0,1,1) is 0.3 out, (-1,1,1) 1.3, (3,3,3) 0.3 out on each axis.
  auto acc = g->getConstAccessor();
  EXPECT_NEAR(acc.getValue(openvdb::Coord(1, 1, 1)), -0.7, 1e-6);
  EXPECT_NEAR(acc.getValue(openvdb::Coord(2, 1, 1)), -0.7, 1e-6);
  EXPECT_NEAR(acc.getValue(openvdb::Coord(0, 1, 1)), 0.3, 1e-6);
  EXPECT_NEAR(acc.getValue(openvdb::Coord(-1, 1, 1)), 1.3, 1e-6);
  EXPECT_NEAR(acc.getValue(openvdb::Coord(3, 3, 3)), std::sqrt(3 * 0.3 * 0.3), 1e-6);
  EXPECT_TRUE(acc.isValueOn(openvdb::Coord(1, 1, 1)));
  EXPECT_FLOAT_EQ(acc.getValue(openvdb::Coord(20, 2, 2)), 3.0f);  // background
  EXPECT_FALSE(acc.isValueOn(openvdb::Coord(20, 2, 2)));
  // A bigger box (tau 0.05, N 16: [0.8, 15.2]^3): the centre is 7.3 deep, beyond the band of 3:
  // inactive at -band.
  const Structure s_big = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.05);
  const VoidContext big = makeVoidContext(s_big, 16, 3.0);
  const openvdb::FloatGrid::Ptr gb = fillVoidGrid(big, -1);
  auto bacc = gb->getConstAccessor();
  EXPECT_FLOAT_EQ(bacc.getValue(openvdb::Coord(8, 8, 8)), -3.0f);
  EXPECT_FALSE(bacc.isValueOn(openvdb::Coord(8, 8, 8)));
  EXPECT_NEAR(bacc.getValue(openvdb::Coord(2, 8, 8)), -1.7, 1e-6);  // 2.5 - 0.8
}

TEST(VoidSdf, FillOfFarApartBoxesEqualsTheFillOfEach) {
  // Two boxes 300 cells apart on each axis: the fill finds its leaves by sorting (box, leaf)
  // pairs rather than marking the 150^3-leaf range between them; a block of 27 cells uses the
  // dense marking. Either way every leaf of each box's fill is there with the same values.
  const double tau = 0.2;
  const Ijk far(300, 300, 300);
  const Structure pair = Structure::uniform(makeGrid({Ijk(0, 0, 0), far}), tau);
  const Structure one = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), tau);
  const Structure other = Structure::uniform(makeGrid({far}), tau);
  const openvdb::FloatGrid::Ptr gp = fillVoidGrid(makeVoidContext(pair, 4, 3), -1);
  const openvdb::FloatGrid::Ptr g1 = fillVoidGrid(makeVoidContext(one, 4, 3), -1);
  const openvdb::FloatGrid::Ptr g2 = fillVoidGrid(makeVoidContext(other, 4, 3), -1);
  ASSERT_GT(g1->activeVoxelCount(), 0u);
  EXPECT_EQ(gp->activeVoxelCount(), g1->activeVoxelCount() + g2->activeVoxelCount());
  EXPECT_EQ(gp->tree().leafCount(), g1->tree().leafCount() + g2->tree().leafCount());
  auto acc = gp->getConstAccessor();
  for (const auto* g : {&g1, &g2}) {
    for (auto it = (*g)->cbeginValueOn(); it; ++it) {
      ASSERT_EQ(acc.getValue(it.getCoord()), *it) << it.getCoord();
      ASSERT_TRUE(acc.isValueOn(it.getCoord()));
    }
  }
  std::vector<Ijk> cells;
  for (int i = 0; i < 27; ++i) cells.push_back(Ijk(i % 3, i / 3 % 3, i / 9));
  const Structure block = Structure::uniform(makeGrid(cells), tau);
  const openvdb::FloatGrid::Ptr gb = fillVoidGrid(makeVoidContext(block, 4, 3), -1);
  auto bacc = gb->getConstAccessor();
  EXPECT_NEAR(bacc.getValue(openvdb::Coord(1, 1, 1)), -0.7, 1e-6);   // cell (0,0,0)'s box
  EXPECT_NEAR(bacc.getValue(openvdb::Coord(9, 9, 9)), -0.7, 1e-6);   // cell (2,2,2)'s box
  EXPECT_NEAR(bacc.getValue(openvdb::Coord(11, 9, 9)), 0.3, 1e-6);   // 0.3 beyond its +x side
  EXPECT_FLOAT_EQ(bacc.getValue(openvdb::Coord(40, 9, 9)), 3.0f);    // background
}

TEST(VoidSdf, ExtractedMeshIsClosedAndFacesIntoTheVoid) {
  const Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.2);
  const VoidContext ctx = makeVoidContext(s, 4, 3);
  const openvdb::FloatGrid::Ptr g = fillVoidGrid(ctx, -1);
  for (double adaptivity : {0.0, 1.0}) {
    const IndexMesh m = extractIndexMesh(*g, adaptivity, nullptr);
    ASSERT_FALSE(m.tris.empty());
    std::vector<int> used(m.xs.size(), 0);
    std::map<std::pair<int32_t, int32_t>, int> edges;
    double volume = 0.0;
    for (const auto& t : m.tris) {
      EXPECT_TRUE(t[0] != t[1] && t[1] != t[2] && t[2] != t[0]);
      for (int k = 0; k < 3; ++k) {
        used[t[k]] = 1;
        ++edges[{t[k], t[(k + 1) % 3]}];
      }
      volume += m.xs[t[0]].dot(m.xs[t[1]].cross(m.xs[t[2]])) / 6.0;
    }
    for (int u : used) EXPECT_EQ(u, 1);  // no unused points
    for (const auto& [e, n] : edges) {   // closed and oriented
      EXPECT_EQ(n, 1);
      const auto rev = edges.find({e.second, e.first});
      EXPECT_TRUE(rev != edges.end() && rev->second == 1);
    }
    // Inward: negative signed volume, within half a sample per face of the box's 2.4^3.
    // Inward: negative signed volume. Every point lies in a voxel with a sign change, so in
    // the cube [0.5, 3.5]^3 of the samples around the box (volumeToMesh without snapping cuts
    // the corners; how much is not asserted here).
    EXPECT_LT(volume, 0.0) << adaptivity;
    EXPECT_GT(volume, -27.0) << adaptivity;
    for (const auto& x : m.xs) {  // index space (x = v + 1/2), not grid indices v
      for (int a = 0; a < 3; ++a) EXPECT_TRUE(x[a] >= 0.5 && x[a] <= 3.5) << x[a];
    }
  }
}

}  // namespace
}  // namespace sfcarve
