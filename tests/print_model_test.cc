// The print mass model (print_model.h) against brute-force integration of the density field,
// defined independently of the closed forms: in world mm, by distances to the void's face
// planes (a point is in the solid layer when it is within the perpendicular perimeter
// thickness of every face plane of the void, i.e. inside the void grown by it).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/goals/objective.h"
#include "sfcarve/goals/spin_objective.h"
#include "sfcarve/goals/stand.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {
namespace {

PrintSettings sparse(double f) {
  PrintSettings ps = prusaSlicerDefaults(f);
  return ps;
}

// World-space unit normals of the three face pairs and the perpendicular distance of a point
// to the plane u_a = value (mm, signed, positive towards +u_a).
struct Planes {
  explicit Planes(const LatticeGeometry& g) : geom(g) {
    for (int a = 0; a < 3; ++a) {
      n[a] = g.A.col((a + 1) % 3).cross(g.A.col((a + 2) % 3)).normalized();
      if (n[a].dot(g.A.col(a)) < 0) n[a] = -n[a];
    }
  }
  double distance(int a, const Eigen::Vector3d& x, double u_plane) const {
    const Eigen::Vector3d on = geom.toWorld(Eigen::Vector3d::Unit(a) * u_plane);
    return n[a].dot(x - on);
  }
  const LatticeGeometry& geom;
  Eigen::Vector3d n[3];
};

// (The midpoint rule puts each face within half a sample of its place: <= 0.3% of the cell
// per face at N = 160; the tests allow 2% of the cell volume.)
// Moments of (rho - f) over the cell (lattice cell `cell`), by the midpoint rule on N^3
// sub-boxes in lattice space (each a parallelepiped of volume D / N^3 whose moments are
// taken as a point mass plus its own second moment), where rho is the slicer's density:
// 0 in the void, 1 within `wall_mm` (perpendicular) of the void (inside its grown box), or
// within a neighbour's slab, f elsewhere. The void is [lo, hi] (lattice units within the cell).
// slab_mm[k]: solid reaching in from face k of the cell, mm perpendicular. bands: world z
// intervals that are solid (the solid caps), mm.
Moments bruteForce(const LatticeGeometry& g, const Ijk& cell, const Eigen::Vector3d& lo,
                   const Eigen::Vector3d& hi, bool has_void, double wall_mm, double f,
                   const std::array<double, 6>& slab_mm, int N,
                   const std::vector<std::pair<double, double>>& bands = {}) {
  const Planes pl(g);
  const double dv = std::abs(g.det()) / (double(N) * N * N);
  const Eigen::Matrix3d own = g.A * g.A.transpose() / (12.0 * N * N);
  Moments m;
  const Eigen::Vector3d base = cell.cast<double>();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      for (int k = 0; k < N; ++k) {
        const Eigen::Vector3d u = base + (Eigen::Vector3d(i, j, k) + Eigen::Vector3d::Constant(0.5)) / N;
        const Eigen::Vector3d x = g.toWorld(u);
        bool in_void = has_void, in_grown = has_void;
        for (int a = 0; a < 3; ++a) {
          const double dlo = pl.distance(a, x, base[a] + lo[a]);  // > 0 above the lower plane
          const double dhi = pl.distance(a, x, base[a] + hi[a]);  // < 0 below the upper plane
          in_void = in_void && dlo > 0 && dhi < 0;
          in_grown = in_grown && dlo > -wall_mm && dhi < wall_mm;
        }
        bool in_slab = false;
        for (int kf = 0; kf < 6; ++kf) {
          const int a = kf / 2;
          const double d = (kf & 1) ? -pl.distance(a, x, base[a] + 1.0) : pl.distance(a, x, base[a]);
          in_slab = in_slab || d < slab_mm[size_t(kf)];
        }
        for (const auto& [z1, z2] : bands) in_slab = in_slab || (x.z() > z1 && x.z() < z2);
        const double rho = in_void ? 0.0 : (in_grown || in_slab) ? 1.0 : f;
        const double w = (rho - f) * dv;
        m.v += w;
        m.p += w * x;
        m.pp += w * (x * x.transpose() + own);
      }
  return m;
}

// |a - b| within tol_v (mm^3) on the volume and the same relative to the length scale L (mm:
// the cell size plus the distance from the origin) on the first and second moments.
void expectNear(const Moments& a, const Moments& b, double tol_v, double L, const std::string& what) {
  EXPECT_NEAR(a.v, b.v, tol_v) << what;
  EXPECT_LT((a.p - b.p).norm(), tol_v * L) << what;
  EXPECT_LT((a.pp - b.pp).norm(), tol_v * L * L) << what;
}

TEST(PrintModel, PerimeterThicknessAndWallFollowTheSlicerFlow) {
  const PrintSettings ps = sparse(0.2);
  // 3 loops of 0.45 mm lines at 0.3 mm layers: 3 (0.45 - 0.3 (1 - pi/4)) mm of solid.
  EXPECT_NEAR(perimeterThicknessMm(ps), 3 * (0.45 - 0.3 * 0.21460183660255172), 1e-12);
  const LatticeGeometry g = LatticeGeometry::make(4.0, 30.0);
  const PrintModel pm = PrintModel::make(ps, g);
  // Faces are 30 deg from vertical: the horizontal thickness is cos(30) of it perpendicular.
  EXPECT_NEAR(pm.wall_mm, perimeterThicknessMm(ps) * std::cos(M_PI / 6), 1e-9);
  EXPECT_NEAR(pm.wall_lat * g.delta(), pm.wall_mm, 1e-12);
  EXPECT_DOUBLE_EQ(minShellForPrintMm(ps), 3 * 0.45);
}

// Closed form (1 - f) E - V against the brute-force density integral, below and above the
// kink (walls thinner and thicker than p'), including per-face offsets.
TEST(PrintModel, ClosedFormMatchesBruteForceDensityIntegral) {
  const LatticeGeometry g = LatticeGeometry::make(6.0, 30.0, Eigen::Vector3d(1.0, -2.0, 0.5));
  const PrintModel pm = PrintModel::make(sparse(0.2), g);
  ASSERT_GT(pm.wall_lat, 0.1);
  ASSERT_LT(pm.wall_lat, 0.3);
  const Ijk cell(1, -1, 2);
  const std::vector<FaceOffsets> cases = {
      {0.3, 0.3, 0.3, 0.3, 0.3, 0.3},     // all walls thicker than p'
      {0.05, 0.05, 0.05, 0.05, 0.05, 0.05},  // all thinner: E = the cell
      {0.0, 0.35, 0.1, 0.25, 0.4, 0.02},  // mixed, one opened side
  };
  for (const FaceOffsets& o : cases) {
    const Moments closed = removedMoments(g, cell, o, pm);
    const Eigen::Vector3d lo(o[0], o[2], o[4]), hi(1 - o[1], 1 - o[3], 1 - o[5]);
    const Moments brute = bruteForce(g, cell, lo, hi, true, pm.wall_mm, pm.infill, {}, 160);
    // removed = -(rho - f) integral.
    Moments neg;
    neg -= brute;
    const double D = std::abs(g.det());
    expectNear(closed, neg, 0.02 * D, 20.0, "offsets " + std::to_string(o[0]) + "..");
  }
}

TEST(PrintModel, NeighbourSlabsMatchBruteForce) {
  const LatticeGeometry g = LatticeGeometry::make(3.0, 30.0);
  PrintModel pm = PrintModel::make(sparse(0.2), g);
  pm.cap_below_mm = pm.cap_above_mm = 0.0;  // the perimeters alone (caps: SolidCapsMatch...)
  ASSERT_GT(pm.wall_lat, 0.2);  // reaches into the neighbours
  const Ijk cell(0, 0, 0);
  // Own void with walls 0.1 and 0.35; neighbour below on axis 0 has a void with wall 0.08
  // towards us, neighbour above on axis 2 has a void with an opened face (no perimeter),
  // neighbour +1 without void (no slab).
  const FaceOffsets own{0.1, 0.35, 0.35, 0.1, 0.1, 0.1};
  const FaceOffsets below0{0.1, 0.08, 0.1, 0.1, 0.1, 0.1};
  FaceOffsets above2{0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  above2[4] = 0.0;
  FaceOffsets own_open = own;
  own_open[5] = 0.0;
  const FaceOffsets solid{0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  // (Void-free carvable neighbours rather than nullptr: the terms in non-carvable neighbours
  // are tested in NonCarvableNeighboursMatchBruteForce.)
  std::array<const FaceOffsets*, 6> nb{&below0, &solid, &solid, &solid, &solid, &above2};
  const Moments closed = removedMoments(g, cell, own_open, nb, pm);
  const double delta = g.delta();
  std::array<double, 6> slab{};
  slab[0] = (pm.wall_lat - 0.08) * delta;  // from the void below, mm
  const Eigen::Vector3d lo(own_open[0], own_open[2], own_open[4]);
  const Eigen::Vector3d hi(1 - own_open[1], 1 - own_open[3], 1 - own_open[5]);
  Moments neg;
  neg -= bruteForce(g, cell, lo, hi, true, pm.wall_mm, pm.infill, slab, 160);
  expectNear(closed, neg, 0.02 * std::abs(g.det()), 6.0, "own void with slabs");

  // A cell without a void gets solid only from its neighbours' slabs; the face to the void
  // above is now present (this side is solid), so that void's perimeters reach in too.
  const Moments closed_solid = removedMoments(g, cell, solid, nb, pm);
  slab[5] = pm.wall_mm;
  Moments neg2;
  neg2 -= bruteForce(g, cell, lo, hi, false, pm.wall_mm, pm.infill, slab, 160);
  expectNear(closed_solid, neg2, 0.02 * std::abs(g.det()), 6.0, "solid cell with a slab");
  EXPECT_LT(closed_solid.v, 0.0);  // it adds mass
}

// Lowest and highest world z of the lattice box cell + [lo, hi], from its 8 vertices.
std::pair<double, double> vertexZRange(const LatticeGeometry& g, const Ijk& cell,
                                       const FaceOffsets& o) {
  double a = 1e300, b = -1e300;
  for (int v = 0; v < 8; ++v) {
    const Eigen::Vector3d u(cell[0] + ((v & 1) ? 1 - o[1] : o[0]),
                            cell[1] + ((v & 2) ? 1 - o[3] : o[2]),
                            cell[2] + ((v & 4) ? 1 - o[5] : o[4]));
    a = std::min(a, g.toWorld(u).z());
    b = std::max(b, g.toWorld(u).z());
  }
  return {a, b};
}

// The solid caps: top_solid_layers x h under the lowest point and bottom_solid_layers x h over
// the highest point of the cell's own void and of its face neighbours' voids are solid (on
// top of the perimeters and slabs), against the brute-force density integral.
TEST(PrintModel, SolidCapsMatchBruteForce) {
  const LatticeGeometry g = LatticeGeometry::make(3.0, 30.0, Eigen::Vector3d(0.5, -1.0, 2.0));
  PrintSettings ps = sparse(0.2);
  ps.top_solid_layers = 3;
  ps.bottom_solid_layers = 4;
  const PrintModel pm = PrintModel::make(ps, g);
  EXPECT_DOUBLE_EQ(pm.cap_below_mm, 3 * 0.3);
  EXPECT_DOUBLE_EQ(pm.cap_above_mm, 4 * 0.3);
  const Ijk cell(1, 0, -1);
  ASSERT_GT(pm.wall_lat, 0.3);
  ASSERT_LT(pm.wall_lat, 0.35);
  const FaceOffsets own{0.4, 0.36, 0.38, 0.4, 0.37, 0.42};  // walls > p': E is not the cell
  const FaceOffsets below0{0.1, 0.3, 0.1, 0.1, 0.1, 0.1};  // wall 0.3 < p': a thin slab
  const FaceOffsets above2{0.2, 0.1, 0.1, 0.3, 0.35, 0.1};
  const FaceOffsets solid{0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  const std::array<const FaceOffsets*, 6> nb{&below0, &solid, &solid, &solid, &solid, &above2};
  auto capsOf = [&](const Ijk& c, const FaceOffsets& o, std::vector<std::pair<double, double>>* b) {
    const auto [zl, zh] = vertexZRange(g, c, o);
    b->emplace_back(zl - 0.9, zl);
    b->emplace_back(zh, zh + 1.2);
  };
  std::vector<std::pair<double, double>> bands;
  capsOf(Ijk(0, 0, -1), below0, &bands);
  capsOf(Ijk(1, 0, 0), above2, &bands);
  std::vector<std::pair<double, double>> with_own = bands;
  capsOf(cell, own, &with_own);
  std::array<double, 6> slab{};
  slab[0] = pm.wall_mm - 0.3 * g.delta();  // the void above (wall 0.35 > p') has no slab

  const Eigen::Vector3d lo(own[0], own[2], own[4]), hi(1 - own[1], 1 - own[3], 1 - own[5]);
  Moments neg;
  neg -= bruteForce(g, cell, lo, hi, true, pm.wall_mm, pm.infill, slab, 160, with_own);
  const double D = std::abs(g.det()), L = 3.0 + g.toWorld(cell.cast<double>()).norm();
  const Moments closed = removedMoments(g, cell, own, nb, pm);
  expectNear(closed, neg, 0.02 * D, L, "own void, caps of three voids");
  PrintModel no_caps = pm;
  no_caps.cap_below_mm = no_caps.cap_above_mm = 0.0;
  const Moments without = removedMoments(g, cell, own, nb, no_caps);
  EXPECT_LT(closed.v, without.v - 0.05 * D);  // the caps add mass (remove less)

  // A cell without a void: the caps of its neighbours' voids only.
  Moments neg2;
  neg2 -= bruteForce(g, cell, lo, hi, false, pm.wall_mm, pm.infill, slab, 160, bands);
  const Moments closed_solid = removedMoments(g, cell, solid, nb, pm);
  expectNear(closed_solid, neg2, 0.02 * D, L, "solid cell, neighbours' caps");
  EXPECT_LT(closed_solid.v, -0.05 * D);
}

// A void next to non-carvable cells (nullptr neighbours) also makes solid what its perimeters
// and caps reach there: the slab of thickness p' - t along each such face and its own caps'
// bands over the whole neighbour cell. Against the brute-force density over the neighbours.
TEST(PrintModel, NonCarvableNeighboursMatchBruteForce) {
  const LatticeGeometry g = LatticeGeometry::make(3.0, 30.0, Eigen::Vector3d(-0.5, 0.25, 1.0));
  const PrintModel pm = PrintModel::make(sparse(0.2), g);
  const Ijk cell(0, 1, 0);
  const FaceOffsets own{0.2, 0.36, 0.3, 0.25, 0.38, 0.15};  // walls below and above p'
  const FaceOffsets solid{0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
  std::array<const FaceOffsets*, 6> carvable{}, none{};
  carvable.fill(&solid);
  const Moments inside = removedMoments(g, cell, own, carvable, pm);
  const Moments all = removedMoments(g, cell, own, none, pm);
  const auto [zl, zh] = vertexZRange(g, cell, own);
  const std::vector<std::pair<double, double>> bands = {{zl - 0.9, zl}, {zh, zh + 0.9}};
  const Planes pl(g);
  Moments neg;
  const double D = std::abs(g.det());
  for (int q = 0; q < 6; ++q) {
    const int a = q / 2;
    Ijk c = cell;
    c[a] += (q & 1) ? 1 : -1;
    const double t_mm = std::max(0.0, pm.wall_mm - own[size_t(q)] * g.delta());
    // The shared face is the plane u_a = cell[a] (q even) or cell[a] + 1 (q odd).
    const double face = cell[a] + ((q & 1) ? 1.0 : 0.0);
    const int N = 100;
    const double dv = D / (double(N) * N * N);
    const Eigen::Matrix3d own_pp = g.A * g.A.transpose() / (12.0 * N * N);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j)
        for (int k = 0; k < N; ++k) {
          const Eigen::Vector3d u =
              c.cast<double>() + (Eigen::Vector3d(i, j, k) + Eigen::Vector3d::Constant(0.5)) / N;
          const Eigen::Vector3d x = g.toWorld(u);
          bool solid_here = std::abs(pl.distance(a, x, face)) < t_mm;
          for (const auto& [z1, z2] : bands) solid_here = solid_here || (x.z() > z1 && x.z() < z2);
          if (!solid_here) continue;
          const double w = (1.0 - pm.infill) * dv;
          neg.v -= w;
          neg.p -= w * x;
          neg.pp -= w * (x * x.transpose() + own_pp);
        }
  }
  const double L = 6.0 + g.toWorld(cell.cast<double>()).norm();
  expectNear(all - inside, neg, 0.03 * D, L, "non-carvable neighbours");
  EXPECT_LT((all - inside).v, -0.1 * D);  // adds mass
}

// boxBandMoments against the midpoint rule over the box: a band through the middle, one
// covering the bottom vertex, one beyond the box (zero) and one containing it (the box).
TEST(PrintModel, BoxBandMomentsMatchMidpointRule) {
  const LatticeGeometry g = LatticeGeometry::make(2.5, 30.0, Eigen::Vector3d(-1.0, 0.5, 0.2));
  const Eigen::Vector3d lo(0.2, -0.7, 1.1), hi(0.9, 0.1, 1.5);
  const double zl = g.toWorld(lo).z(), zh = g.toWorld(hi).z();
  const Eigen::Vector3d ref(0.3, 0.2, 1.0);
  for (const auto& [z1, z2] : std::vector<std::pair<double, double>>{
           {zl + 0.3 * (zh - zl), zl + 0.55 * (zh - zl)}, {zl - 1.0, zl + 0.2 * (zh - zl)},
           {zh + 0.1, zh + 1.0}, {zl - 1.0, zh + 1.0}}) {
    const int N = 200;
    Moments brute;
    const Eigen::Vector3d w = hi - lo;
    const double dv = std::abs(g.det()) * w.prod() / (double(N) * N * N);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j)
        for (int k = 0; k < N; ++k) {
          const Eigen::Vector3d t = (Eigen::Vector3d(i, j, k) + Eigen::Vector3d::Constant(0.5)) / N;
          const Eigen::Vector3d u = lo + t.cwiseProduct(w);
          const Eigen::Vector3d x = g.toWorld(u) - ref;
          if (!(x.z() + ref.z() > z1 && x.z() + ref.z() < z2)) continue;
          brute.v += dv;
          brute.p += dv * x;
          brute.pp += dv * x * x.transpose();
        }
    const Moments closed = boxBandMoments(g, lo, hi, z1, z2, ref);
    const double vol = std::abs(g.det()) * w.prod();
    expectNear(closed, brute, 0.005 * vol, 5.0, "band " + std::to_string(z1));
  }
  EXPECT_EQ(boxBandMoments(g, lo, hi, zh + 0.1, zh + 1.0).v, 0.0);
  const Moments whole = boxMoments(g, lo, hi, ref);
  const Moments all = boxBandMoments(g, lo, hi, zl - 1, zh + 1, ref);
  EXPECT_DOUBLE_EQ(whole.v, all.v);
}

TEST(PrintModel, DerivativeMatchesFiniteDifferencesAroundTheKink) {
  const LatticeGeometry g = LatticeGeometry::make(5.0, 30.0, Eigen::Vector3d(3, 4, 5));
  const PrintModel pm = PrintModel::make(sparse(0.3), g);
  const Ijk cell(2, 1, 0);
  const double kink = pm.wall_lat;
  const double h = 1e-6;
  for (double tau : {0.02, kink - 1e-3, kink + 1e-3, 0.3, 0.45}) {
    const Moments d = removedMomentsDerivative(g, cell, tau, pm);
    const Moments a = removedMoments(g, cell, tau + h, pm), b = removedMoments(g, cell, tau - h, pm);
    const double fd_v = (a.v - b.v) / (2 * h);
    EXPECT_NEAR(d.v, fd_v, 1e-5 * std::max(1.0, std::abs(fd_v))) << "tau " << tau;
    EXPECT_LT((d.p - (a.p - b.p) / (2 * h)).norm(), 1e-4 * std::max(1.0, d.p.norm())) << tau;
    EXPECT_LT((d.pp - (a.pp - b.pp) / (2 * h)).norm(), 1e-4 * std::max(1.0, d.pp.norm())) << tau;
  }
  // One-sided at the kink itself: the left derivative is that of the tau <= p' branch.
  const Moments dl = removedMomentsDerivative(g, cell, kink, pm);
  const Moments a = removedMoments(g, cell, kink, pm), b = removedMoments(g, cell, kink - h, pm);
  EXPECT_NEAR(dl.v, (a.v - b.v) / h, 1e-4 * std::abs(dl.v));
  const Moments c = removedMoments(g, cell, kink + h, pm);
  const Moments dr = removedMomentsDerivative(g, cell, kink + 2 * h, pm);
  EXPECT_NEAR(dr.v, (c.v - a.v) / h, 1e-4 * std::abs(dr.v));
  EXPECT_GT(std::abs(dr.v - dl.v), 0.1 * std::abs(dl.v));  // a real kink
}

TEST(PrintModel, ObjectiveJacobianMatchesFiniteDifferences) {
  const LatticeGeometry g = LatticeGeometry::make(5.0, 30.0);
  const PrintModel pm = PrintModel::make(sparse(0.2), g);
  std::vector<Ijk> cells;
  for (int i = 0; i < 4; ++i)
    for (int k = 0; k < 3; ++k) cells.emplace_back(i, i % 2, k);
  Moments base = boxMoments(g, Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(5, 3, 4));
  base.v *= 0.2;
  base.p *= 0.2;
  base.pp *= 0.2;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.01, 0.49);
  std::vector<double> tau(cells.size());
  for (auto& t : tau) t = u(rng);
  tau[0] = pm.wall_lat + 0.01;
  tau[1] = pm.wall_lat - 0.01;
  const ObjectivePtr goals[] = {
      std::make_shared<StandObjective>(Eigen::Vector2d(1.0, 2.0)),
      std::make_shared<SpinObjective>("spin", Eigen::Vector3d(1.0, 2.0, -3.0), 2,
                                      SpinWeights{1.0, 1.0, 1.0})};
  for (const ObjectivePtr& spec : goals) {
    const UniformTauObjective obj(spec, g, base, cells, pm);
    const int m = obj.numResiduals();
    std::vector<double> r(m), jac(size_t(m) * cells.size());
    ASSERT_TRUE(obj.Evaluate(tau.data(), r.data(), jac.data()));
    // Moments are those of the closed form.
    Moments expect = base;
    for (size_t i = 0; i < cells.size(); ++i) expect -= removedMoments(g, cells[i], tau[i], pm);
    const Moments got = obj.moments(tau.data());
    EXPECT_NEAR(got.v, expect.v, 1e-9 * std::abs(expect.v));
    EXPECT_LT((got.p - expect.p).norm(), 1e-9 * expect.p.norm());
    for (size_t i = 0; i < cells.size(); ++i) {
      const double h = 1e-7;
      std::vector<double> tp = tau, tm = tau, rp(m), rm(m);
      tp[i] += h;
      tm[i] -= h;
      ASSERT_TRUE(obj.Evaluate(tp.data(), rp.data(), nullptr));
      ASSERT_TRUE(obj.Evaluate(tm.data(), rm.data(), nullptr));
      for (int k = 0; k < m; ++k) {
        const double fd = (rp[size_t(k)] - rm[size_t(k)]) / (2 * h);
        EXPECT_NEAR(jac[i * size_t(m) + size_t(k)], fd, 1e-5 * std::max(1.0, std::abs(fd)))
            << "goal " << spec->name() << " cell " << i << " residual " << k;
      }
    }
  }
}

// f = 1 is the solid model bit for bit: removed moments, objective and energy.
TEST(PrintModel, SolidInfillReproducesTheSolidModelExactly) {
  const LatticeGeometry g = LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(0.3, 0.1, -0.2));
  const PrintModel pm = PrintModel::make(sparse(1.0), g);
  ASSERT_TRUE(pm.solid());
  auto grid = std::make_shared<CellGrid>();
  grid->geom = g;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 2; ++k) grid->cells.emplace_back(i, j, k);
  grid->rebuildLookup();
  Structure s = Structure::uniform(grid, 0.2);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 0.5);
  for (auto& o : s.off)
    for (auto& x : o) x = u(rng);
  s.off[3].fill(0.5);
  const Eigen::Vector3d ref(1, 2, 3);
  const Moments a = voidMoments(s, ref), b = removedMoments(s, pm, ref);
  EXPECT_EQ(a.v, b.v);
  EXPECT_TRUE(a.p == b.p);
  EXPECT_TRUE(a.pp == b.pp);
  for (size_t c = 0; c < s.off.size(); ++c) {
    const Moments x = hollowBoxMoments(g, grid->cells[c], s.off[c]);
    const Moments y = removedMoments(g, grid->cells[c], s.off[c], pm);
    EXPECT_EQ(x.v, y.v);
    EXPECT_TRUE(x.pp == y.pp);
  }
  const Moments body = boxMoments(g, Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(4, 4, 3));
  const ObjectivePtr stand = std::make_shared<StandObjective>(Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(energy(body, s, *stand), energy(body, s, *stand, pm));
  std::vector<double> tau(grid->size());
  for (auto& t : tau) t = u(rng);
  const ObjectivePtr goals[] = {stand, std::make_shared<SpinObjective>(
                                           "spin", Eigen::Vector3d::Zero(), 2,
                                           SpinWeights{1.0, 1.0, 1.0})};
  for (const ObjectivePtr& spec : goals) {
    const UniformTauObjective o1(spec, g, body, grid->cells), o2(spec, g, body, grid->cells, pm);
    const int m = o1.numResiduals();
    std::vector<double> r1(m), r2(m), j1(m * tau.size()), j2(m * tau.size());
    ASSERT_TRUE(o1.Evaluate(tau.data(), r1.data(), j1.data()));
    ASSERT_TRUE(o2.Evaluate(tau.data(), r2.data(), j2.data()));
    EXPECT_EQ(r1, r2);
    EXPECT_EQ(j1, j2);
  }
}

// With sparse infill a small void adds mass, a large one removes it.
TEST(PrintModel, SmallVoidsAddMassLargeVoidsRemoveIt) {
  const PrintSettings ps = sparse(0.2);
  const LatticeGeometry small = LatticeGeometry::make(2.0, 30.0);
  const LatticeGeometry large = LatticeGeometry::make(40.0, 30.0);
  const double tmin = 0.25;
  const Ijk c(0, 0, 0);
  EXPECT_LT(removedMoments(small, c, tmin / small.delta(), PrintModel::make(ps, small)).v, 0.0);
  EXPECT_GT(removedMoments(large, c, tmin / large.delta(), PrintModel::make(ps, large)).v, 0.0);
  // The automatic minimum cell: its void at tmin walls is 2 perimeter thicknesses wide.
  const double cell = minCellForPrintMm(ps, tmin, 30.0);
  const LatticeGeometry gm = LatticeGeometry::make(cell, 30.0);
  EXPECT_GE(gm.delta() - 2 * tmin, 2 * perimeterThicknessMm(ps) - 1e-9);
  const LatticeGeometry gl = LatticeGeometry::make(cell * 0.97, 30.0);
  EXPECT_LT(gl.delta() - 2 * tmin, 2 * perimeterThicknessMm(ps));
  EXPECT_EQ(minCellForPrintMm(sparse(1.0), tmin, 30.0), 0.0);
}

TEST(PrintModel, ReadsPrusaSlicerConfig) {
  const std::string path = ::testing::TempDir() + "/print_model_test.ini";
  {
    std::ofstream f(path);
    f << "# generated by PrusaSlicer 2.5.0\n; comment\nfill_density = 15%\nperimeters = 2\n"
         "extrusion_width = 0.5\nperimeter_extrusion_width = 0\n"
         "top_solid_layers = 5\nbottom_solid_layers = 4\nlayer_height = 0.2\n"
         "fill_pattern = gyroid\nunrelated = 3\n";
  }
  PrintSettings ps = prusaSlicerDefaults();
  readSlicerConfig(path, &ps);
  EXPECT_DOUBLE_EQ(ps.infill_fraction, 0.15);
  EXPECT_EQ(ps.perimeters, 2);
  EXPECT_DOUBLE_EQ(ps.extrusion_width_mm, 0.5);  // perimeter width 0 = use extrusion_width
  EXPECT_EQ(ps.top_solid_layers, 5);
  EXPECT_EQ(ps.bottom_solid_layers, 4);
  EXPECT_DOUBLE_EQ(ps.layer_height_mm, 0.2);
  EXPECT_EQ(ps.fill_pattern, "gyroid");
  EXPECT_DOUBLE_EQ(ps.first_layer_height_mm, 0.35);  // not in the file: the default
  {
    std::ofstream f(path);
    f << "layer_height = 0.2\nfirst_layer_height = 150%\n";
  }
  readSlicerConfig(path, &ps);
  EXPECT_NEAR(ps.first_layer_height_mm, 0.3, 1e-12);  // percent of the layer height
  {
    std::ofstream f(path);
    f << "layer_height = 0.2\nperimeter_extrusion_width = 225%\nfill_density = 0.3\n";
  }
  readSlicerConfig(path, &ps);
  EXPECT_NEAR(ps.extrusion_width_mm, 0.45, 1e-12);  // percent of the layer height
  EXPECT_DOUBLE_EQ(ps.infill_fraction, 0.3);
  {
    std::ofstream f(path);
    f << "perimeters = two\n";
  }
  EXPECT_THROW(readSlicerConfig(path, &ps), Error);
  EXPECT_THROW(readSlicerConfig(path + ".missing", &ps), Error);
}

TEST(PrintModel, FirstLayerHeightIsTheSlicers) {
  EXPECT_DOUBLE_EQ(prusaSlicerDefaults().first_layer_height_mm, 0.35);
  EXPECT_DOUBLE_EQ(curaDefaults().first_layer_height_mm, 0.2);
  PrintSettings ps = curaDefaults();
  applySlicerSettings({{"layer_height_0", "0.3"}}, "test", &ps);
  EXPECT_DOUBLE_EQ(ps.first_layer_height_mm, 0.3);
  ps.first_layer_height_mm = 0.0;
  std::string err;
  EXPECT_FALSE(ps.IsValid(&err));
  EXPECT_NE(err.find("first layer height"), std::string::npos) << err;
}

}  // namespace
}  // namespace sfcarve
