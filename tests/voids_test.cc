#include "sfcarve/voids/voids.h"

#include <gtest/gtest.h>
#include <openvdb/tools/Diagnostics.h>
#include <tbb/global_control.h>

#include <cmath>
#include <memory>
#include <random>

#include "sfcarve/geometry/body.h"
#include "sfcarve/optimize/dither.h"
#include "sfcarve/core/error.h"
#include "sfcarve/geometry/topology.h"

namespace sfcarve {
namespace {

constexpr double kEdgeMm = 2.0;

std::shared_ptr<CellGrid> makeGrid(const std::vector<Ijk>& cells) {
  auto g = std::make_shared<CellGrid>();
  g->geom = LatticeGeometry::make(kEdgeMm, 30.0, Eigen::Vector3d(3.0, -1.0, 5.0));
  g->cells = cells;
  g->rebuildLookup();
  return g;
}

std::vector<Ijk> block(int nx, int ny, int nz) {
  std::vector<Ijk> c;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) c.emplace_back(i, j, k);
  return c;
}

// Opens the face between cells a and a + e_axis (offset 0 on both sides).
void openFace(Structure* s, const Ijk& a, int axis) {
  Ijk b = a;
  b[axis] += 1;
  const int32_t ia = s->grid->find(a), ib = s->grid->find(b);
  ASSERT_GE(ia, 0);
  ASSERT_GE(ib, 0);
  s->off[ia][2 * axis + 1] = 0.0;
  s->off[ib][2 * axis] = 0.0;
}

// Lattice-space box of a cell.
void cellBox(const Structure& s, size_t id, Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  const Ijk& c = s.grid->cells[id];
  for (int a = 0; a < 3; ++a) {
    (*lo)[a] = c[a] + s.off[id][2 * a];
    (*hi)[a] = c[a] + 1.0 - s.off[id][2 * a + 1];
  }
}

// Largest distance (index units) from a mesh vertex to the surface of the nearest box, by brute
// force over all hollow cells.
double maxVertexDeviation(const Structure& s, const TriMesh& mesh, int n) {
  const LatticeGeometry& g = s.grid->geom;
  double worst = 0.0;
  for (const auto& p : mesh.vertices) {
    const Eigen::Vector3d x = g.toLattice(p) * n;
    double best = std::numeric_limits<double>::infinity();
    for (size_t id = 0; id < s.grid->size(); ++id) {
      if (!s.hasVoid(id)) continue;
      Eigen::Vector3d lo, hi;
      cellBox(s, id, &lo, &hi);
      lo *= n;
      hi *= n;
      // Distance to the box surface: outside -> Euclidean, inside -> nearest face.
      const Eigen::Vector3d dout = (lo - x).cwiseMax(x - hi).cwiseMax(0.0);
      double d = dout.norm();
      if (d == 0.0) d = (x - lo).cwiseMin(hi - x).minCoeff();
      best = std::min(best, d);
    }
    worst = std::max(worst, best);
  }
  return worst;
}

// Bounds on the enclosed volume (mm^3) when every face may move by up to half a sample.
void volumeBounds(const Structure& s, int n, double* vmin, double* vmax) {
  const double det = std::abs(s.grid->geom.det());
  *vmin = *vmax = 0.0;
  for (size_t id = 0; id < s.grid->size(); ++id) {
    if (!s.hasVoid(id)) continue;
    Eigen::Vector3d lo, hi;
    cellBox(s, id, &lo, &hi);
    const Eigen::Vector3d w = hi - lo;
    const Eigen::Vector3d e = Eigen::Vector3d::Constant(1.0 / n);
    *vmax += det * (w + e).prod();
    *vmin += det * (w - e).cwiseMax(0.0).prod();
  }
}

struct Checked {
  VoidMeshResult r;
  MeshTopology topo;
  double volume = 0.0;  // enclosed (positive) void volume from the mesh, mm^3
};

Checked run(const Structure& s, const VoidMeshOptions& o = {}) {
  Checked c;
  c.r = meshVoids(s, o);
  c.topo = analyzeTopology(c.r.mesh);
  c.volume = -meshMoments(c.r.mesh).v;
  return c;
}

void expectGoodShells(const Checked& c) {
  EXPECT_TRUE(c.r.closed);
  EXPECT_EQ(c.topo.boundary_edges, 0u);
  EXPECT_EQ(c.topo.nonmanifold_edges, 0u);
  EXPECT_EQ(c.topo.misoriented_edges, 0u);
  EXPECT_EQ(c.topo.degenerate_triangles, 0u);
  for (const auto& sh : c.topo.shells) {
    EXPECT_TRUE(sh.is_void);
    EXPECT_LT(sh.signed_volume_mm3, 0.0);
  }
  EXPECT_EQ(c.r.shells, c.topo.shells.size());
  EXPECT_EQ(c.r.triangles, c.r.mesh.triangles.size());
}

void expectNoUnusedOrDuplicatePoints(const TriMesh& m) {
  std::vector<int> used(m.vertices.size(), 0);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) used[t[k]] = 1;
  for (size_t i = 0; i < used.size(); ++i) EXPECT_TRUE(used[i]) << "unused vertex " << i;
  std::vector<Eigen::Vector3d> v = m.vertices;
  std::sort(v.begin(), v.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  });
  EXPECT_TRUE(std::adjacent_find(v.begin(), v.end()) == v.end()) << "duplicated vertex";
}

TEST(Voids, TransformMapsIndexToLattice) {
  const auto g = makeGrid({Ijk(0, 0, 0)});
  for (int n : {2, 4, 7}) {
    const auto t = shearedTransform(g->geom, n);
    // Grid index v is the sample at index-space x = v + 1/2, lattice u = x / N: no sample
    // lies on a cell boundary.
    for (int a = 0; a < 3; ++a) {
      openvdb::Vec3d x(-0.5, -0.5, -0.5);
      x[a] = n - 0.5;
      const openvdb::Vec3d p = t->indexToWorld(x);
      const Eigen::Vector3d want = g->geom.origin + g->geom.A.col(a);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(p[c], want[c], 1e-12);
    }
    const openvdb::Vec3d p0 = t->indexToWorld(openvdb::Vec3d(0, 0, 0));
    const Eigen::Vector3d want0 = g->geom.toWorld(Eigen::Vector3d::Constant(0.5 / n));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p0[c], want0[c], 1e-12);
    const Eigen::Vector3d u(0.3, -1.7, 2.25);
    const openvdb::Vec3d p = t->indexToWorld(
        openvdb::Vec3d(u.x() * n - 0.5, u.y() * n - 0.5, u.z() * n - 0.5));
    const Eigen::Vector3d want = g->geom.toWorld(u);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p[c], want[c], 1e-12);
  }
}

TEST(Voids, ViewingGridIsNotALevelSetAndSaysWhatItHolds) {
  Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.2);
  const auto r = meshVoids(s);
  ASSERT_TRUE(r.grid);
  EXPECT_EQ(r.grid->getName(), "voids");
  // Distances in samples on a sheared map: not a level set in OpenVDB's sense.
  EXPECT_EQ(r.grid->getGridClass(), openvdb::GRID_UNKNOWN);
  EXPECT_FALSE(openvdb::tools::checkLevelSet(*r.grid).empty());
  EXPECT_FLOAT_EQ(r.grid->background(), 3.0f);
  const openvdb::Vec3d p = r.grid->transform().indexToWorld(openvdb::Vec3d(-0.5, 3.5, -0.5));
  const Eigen::Vector3d want = s.grid->geom.origin + s.grid->geom.A.col(1);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(p[c], want[c], 1e-12);
  // The values are the union SDF in samples (box [0.8, 3.2]^3, sample v at x = v + 1/2).
  auto acc = r.grid->getConstAccessor();
  EXPECT_NEAR(acc.getValue(openvdb::Coord(1, 1, 1)), -0.7, 1e-5);
  EXPECT_NEAR(acc.getValue(openvdb::Coord(-1, 1, 1)), 1.3, 1e-5);
  // Metadata that says so.
  for (const char* key : {"value", "sfcarve_sdf_units", "index_to_world", "grid_class_note"}) {
    const auto m = r.grid->getMetadata<openvdb::StringMetadata>(key);
    ASSERT_TRUE(m) << key;
    EXPECT_FALSE(m->value().empty()) << key;
  }
  const std::string value = r.grid->metaValue<std::string>("value");
  EXPECT_NE(value.find("samples"), std::string::npos) << value;
  EXPECT_NE(value.find("negative inside"), std::string::npos) << value;
  EXPECT_NE(r.grid->metaValue<std::string>("index_to_world").find("(v + 1/2) / N"),
            std::string::npos);
  EXPECT_NE(r.grid->metaValue<std::string>("grid_class_note").find("not an OpenVDB level set"),
            std::string::npos);
  EXPECT_EQ(r.grid->metaValue<int32_t>("sfcarve_samples_per_cell"), 4);
  EXPECT_EQ(r.grid->metaValue<double>("sfcarve_band_samples"), 3.0);
  const openvdb::Vec3d o = r.grid->metaValue<openvdb::Vec3d>("lattice_origin_mm");
  const openvdb::Vec3d a2 = r.grid->metaValue<openvdb::Vec3d>("lattice_a2_mm");
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(o[c], s.grid->geom.origin[c]);
    EXPECT_EQ(a2[c], s.grid->geom.A(c, 1));
  }
  // The rhombohedral lattice map is sheared: no uniform voxels (one reason it is no level set).
  EXPECT_FALSE(r.grid->hasUniformVoxels());
}

TEST(Voids, SingleBox) {
  const double tau = 0.2;
  Structure s = Structure::uniform(makeGrid({Ijk(2, -1, 3)}), tau);
  for (int n : {4, 6}) {
    VoidMeshOptions o;
    o.samples_per_cell = n;
    const Checked c = run(s, o);
    expectGoodShells(c);
    EXPECT_EQ(c.r.carved_cells, 1u);
    EXPECT_EQ(c.r.cavities, 1u);
    EXPECT_EQ(c.r.colours, 1u);
    ASSERT_EQ(c.topo.shells.size(), 1u);
    const double det = std::abs(s.grid->geom.det());
    const double w = 1.0 - 2.0 * tau;
    EXPECT_NEAR(c.r.predicted.v, det * w * w * w, 1e-12);
    // Every face within half a sample (1/(2N) lattice units) of its plane.
    EXPECT_GT(c.volume, det * std::pow(w - 1.0 / n, 3));
    EXPECT_LT(c.volume, det * std::pow(w + 1.0 / n, 3));
    EXPECT_LE(maxVertexDeviation(s, c.r.mesh, n), 0.5);
    EXPECT_LE(c.r.max_deviation_samples, 0.5);
    // Planar simplification: a box is 6 rectangles, 2 triangles each, 8 corner points.
    EXPECT_EQ(c.r.triangles, 12u);
    EXPECT_EQ(c.r.mesh.vertices.size(), 8u);
    expectNoUnusedOrDuplicatePoints(c.r.mesh);
    // Centroid of the void matches the box centre (within a sample).
    const Moments m = meshMoments(c.r.mesh);
    const Eigen::Vector3d centre = s.grid->geom.toWorld(Eigen::Vector3d(2.5, -0.5, 3.5));
    EXPECT_LT((m.centreOfMass() - centre).norm(), kEdgeMm / n);
  }
}

TEST(Voids, MergedCavityIsOneShell) {
  Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0), Ijk(1, 0, 0)}), 0.2);
  openFace(&s, Ijk(0, 0, 0), 0);
  const Checked c = run(s);
  expectGoodShells(c);
  EXPECT_EQ(c.r.cavities, 1u);
  EXPECT_EQ(c.r.colours, 1u);
  ASSERT_EQ(c.topo.shells.size(), 1u);
  const double det = std::abs(s.grid->geom.det());
  const double n = 4.0, e = 1.0 / n;
  // One box [0.2, 1.8] x [0.2, 0.8]^2 with faces within half a sample.
  EXPECT_GT(c.volume, det * (1.6 - e) * (0.6 - e) * (0.6 - e));
  EXPECT_LT(c.volume, det * (1.6 + e) * (0.6 + e) * (0.6 + e));
  EXPECT_NEAR(c.r.predicted.v, det * 1.6 * 0.36, 1e-12);
  EXPECT_LE(maxVertexDeviation(s, c.r.mesh, 4), 0.5);
  // No vertex on the shared face's interior (a spurious wall would put some there).
  for (const auto& p : c.r.mesh.vertices) {
    const Eigen::Vector3d u = s.grid->geom.toLattice(p);
    const bool onFace = std::abs(u.x() - 1.0) < 0.2 && u.y() > 0.3 && u.y() < 0.7 &&
                        u.z() > 0.3 && u.z() < 0.7;
    EXPECT_FALSE(onFace) << u.transpose();
  }
}

TEST(Voids, MergedCavitiesWithStepsAndCorners) {
  // 2x2x1 block, all internal faces open, one cell narrower: one cavity, one shell.
  Structure s = Structure::uniform(makeGrid(block(2, 2, 1)), 0.2);
  openFace(&s, Ijk(0, 0, 0), 0);
  openFace(&s, Ijk(0, 1, 0), 0);
  openFace(&s, Ijk(0, 0, 0), 1);
  openFace(&s, Ijk(1, 0, 0), 1);
  s.off[s.grid->find(Ijk(1, 1, 0))][4] = 0.3;  // a step on the lower z face
  const Checked c = run(s);
  expectGoodShells(c);
  EXPECT_EQ(c.r.cavities, 1u);
  EXPECT_EQ(c.topo.shells.size(), 1u);
  double vmin, vmax;
  volumeBounds(s, 4, &vmin, &vmax);
  EXPECT_GT(c.volume, vmin);
  EXPECT_LT(c.volume, vmax);
  EXPECT_LE(maxVertexDeviation(s, c.r.mesh, 4), 0.5);
}

TEST(Voids, ThinWallGivesTwoSeparateShells) {
  const double tau = 0.07;  // wall 0.14 lattice units = 0.56 samples at N = 4
  Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0), Ijk(1, 0, 0)}), tau);
  const Checked c = run(s);
  expectGoodShells(c);
  EXPECT_EQ(c.r.cavities, 2u);
  EXPECT_EQ(c.r.colours, 2u);
  ASSERT_EQ(c.topo.shells.size(), 2u);
  // The shells are separated by the plane u1 = 1 (strictly), so they cannot intersect.
  double maxLeft = -1e9, minRight = 1e9;
  for (const auto& sh : c.topo.shells) {
    double lo = 1e9, hi = -1e9;
    for (int32_t t : sh.triangles)
      for (int k = 0; k < 3; ++k) {
        const double u = s.grid->geom.toLattice(c.r.mesh.vertices[c.r.mesh.triangles[t][k]]).x();
        lo = std::min(lo, u);
        hi = std::max(hi, u);
      }
    if (hi < 1.0) maxLeft = std::max(maxLeft, hi);
    if (lo > 1.0) minRight = std::min(minRight, lo);
  }
  EXPECT_LT(maxLeft, 1.0);
  EXPECT_GT(minRight, 1.0);
  EXPECT_GT(minRight - maxLeft, 0.0);
  double vmin, vmax;
  volumeBounds(s, 4, &vmin, &vmax);
  EXPECT_GT(c.volume, vmin);
  EXPECT_LT(c.volume, vmax);
}

TEST(Voids, ThinWallInsideOneCavityIsKept) {
  // U-shaped cavity: 2x2 cells, faces open except a 0.14 thick wall between (0,0) and (0,1).
  Structure s = Structure::uniform(makeGrid(block(2, 2, 1)), 0.2);
  openFace(&s, Ijk(0, 0, 0), 0);
  openFace(&s, Ijk(1, 0, 0), 1);
  openFace(&s, Ijk(0, 1, 0), 0);
  s.off[s.grid->find(Ijk(0, 0, 0))][3] = 0.07;
  s.off[s.grid->find(Ijk(0, 1, 0))][2] = 0.07;
  const Checked c = run(s);
  expectGoodShells(c);
  EXPECT_EQ(c.r.cavities, 1u);
  EXPECT_EQ(c.topo.shells.size(), 1u);
  EXPECT_LE(maxVertexDeviation(s, c.r.mesh, 4), 0.5);
  double vmin, vmax;
  volumeBounds(s, 4, &vmin, &vmax);
  EXPECT_GT(c.volume, vmin);
  EXPECT_LT(c.volume, vmax);
}

Structure randomBlock(int n, unsigned seed, double open_prob) {
  Structure s = Structure::uniform(makeGrid(block(n, n, n)), 0.2);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> tau(0.06, 0.35), u01(0.0, 1.0);
  for (auto& o : s.off)
    for (double& v : o) v = tau(rng);
  for (size_t id = 0; id < s.grid->size(); ++id) {
    if (u01(rng) < 0.1) s.off[id].fill(0.5);  // some solid cells
  }
  for (size_t id = 0; id < s.grid->size(); ++id)
    for (int a = 0; a < 3; ++a) {
      Ijk m = s.grid->cells[id];
      m[a] += 1;
      if (s.grid->find(m) >= 0 && u01(rng) < open_prob) openFace(&s, s.grid->cells[id], a);
    }
  return s;
}

// A realistic structure: a random tau field on an nx x ny x nz block dithered at tau_min
// (merged cavities with steps and internal walls of 2 tau_min). `ghost_frac` of the cells get
// tau < tau_min / 2 (dither seeds), some more a tau in the ghost range.
Structure ditheredBlock(int nx, int ny, int nz, unsigned seed, double tau_min,
                        double ghost_frac) {
  auto g = makeGrid(block(nx, ny, nz));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> tau(g->size());
  for (double& t : tau) {
    const double r = u01(rng);
    if (r < ghost_frac) {
      t = 0.5 * tau_min * u01(rng);
    } else if (r < ghost_frac + 0.1) {
      t = tau_min * (0.5 + 0.5 * u01(rng));
    } else {
      t = tau_min + (0.45 - tau_min) * u01(rng);
    }
  }
  DitherOptions o;
  o.tau_min = tau_min;
  return dither(g, tau, o).structure;
}

TEST(Voids, RandomBlockIsClosedAndCompact) {
  for (unsigned seed : {1u, 2u}) for (double ad : {0.0, 1.0}) {
    const Structure s = randomBlock(6, seed, seed == 1 ? 0.0 : 0.15);
    VoidMeshOptions o;
    o.adaptivity = ad;
    const Checked c = run(s, o);
    expectGoodShells(c);
    EXPECT_GT(c.r.carved_cells, 150u);
    EXPECT_EQ(c.topo.shells.size(), c.r.cavities);
    EXPECT_LE(double(c.r.triangles), 24.0 * c.r.carved_cells)
        << c.r.triangles << " triangles for " << c.r.carved_cells << " cells";
    EXPECT_LE(maxVertexDeviation(s, c.r.mesh, 4), 0.5);
    expectNoUnusedOrDuplicatePoints(c.r.mesh);
    double vmin, vmax;
    volumeBounds(s, 4, &vmin, &vmax);
    EXPECT_GT(c.volume, vmin);
    EXPECT_LT(c.volume, vmax);
    std::printf("seed %u adaptivity %.0f: cells %zu cavities %zu colours %zu shells %zu tris %zu "
                "(%.1f/cell) fallbacks %zu dev %.3f vol %.4f pred %.4f\n",
                seed, ad, c.r.carved_cells, c.r.cavities, c.r.colours, c.r.shells, c.r.triangles,
                double(c.r.triangles) / c.r.carved_cells, c.r.fallbacks,
                c.r.max_deviation_samples, c.volume, c.r.predicted.v);
  }
}

TEST(Voids, DeterministicForAnyThreadCount) {
  const Structure s = randomBlock(6, 3, 0.1);
  VoidMeshResult a, b;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    a = meshVoids(s);
  }
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
    b = meshVoids(s);
  }
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  ASSERT_EQ(a.mesh.triangles.size(), b.mesh.triangles.size());
  for (size_t i = 0; i < a.mesh.vertices.size(); ++i) {
    ASSERT_EQ(a.mesh.vertices[i], b.mesh.vertices[i]) << i;
  }
  for (size_t i = 0; i < a.mesh.triangles.size(); ++i) {
    ASSERT_EQ(a.mesh.triangles[i], b.mesh.triangles[i]) << i;
  }
  // Same grid: same active voxels and values.
  ASSERT_EQ(a.grid->activeVoxelCount(), b.grid->activeVoxelCount());
  auto bacc = b.grid->getConstAccessor();
  for (auto it = a.grid->cbeginValueOn(); it; ++it) {
    ASSERT_EQ(*it, bacc.getValue(it.getCoord()));
  }
}

TEST(Voids, SnappingRestoresCornersAtAnyAdaptivity) {
  // tau = 0.3 at N = 4: box planes 0.2 sample from the nearest inside samples.
  Structure s = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.3);
  const double det = std::abs(s.grid->geom.det()), exact = det * 0.4 * 0.4 * 0.4;
  for (double ad : {0.0, 1.0}) {
    VoidMeshOptions o;
    o.adaptivity = ad;
    const Checked snapped = run(s, o);
    expectGoodShells(snapped);
    EXPECT_NEAR(snapped.volume, exact, 1e-6 * exact) << ad;
    EXPECT_LT(maxVertexDeviation(s, snapped.r.mesh, 4), 1e-6);
    o.snap = false;
    o.max_deviation_samples = 2.0;
    const Checked plain = run(s, o);
    EXPECT_TRUE(plain.r.closed);
    EXPECT_LT(plain.volume, 0.9 * exact) << ad;  // volumeToMesh alone cuts the corners
    std::printf("1.6-sample box, adaptivity %.0f: volumeToMesh alone keeps %.1f%% of the volume\n",
                ad, 100.0 * plain.volume / exact);  // docs/method.md section 13
  }
}

// The mesh as a slicer sees it: every coordinate rounded to float32, equal positions welded.
TriMesh float32Welded(const TriMesh& m) {
  TriMesh q = m;
  for (auto& v : q.vertices)
    for (int a = 0; a < 3; ++a) v[a] = double(float(v[a]));
  return weldVertices(q, 0.0);
}

TEST(Voids, DitheredStructuresStayManifoldInFloat32) {
  for (int n : {4, 8}) {
    for (double gf : {0.3, 0.6}) for (double ad : {0.0, 1.0}) {
      SCOPED_TRACE("N " + std::to_string(n) + " ghosts " + std::to_string(gf) + " adaptivity " +
                   std::to_string(ad));
      Structure s = ditheredBlock(10, 10, 10, 7, 0.127, gf);
      snapSmallVoids(&s, 0.127, 2.0 / n);  // as carve does (min_void_samples = 2)
      VoidMeshOptions o;
      o.samples_per_cell = n;
      o.adaptivity = ad;
      const Checked c = run(s, o);
      EXPECT_TRUE(c.r.closed);
      EXPECT_EQ(c.topo.boundary_edges + c.topo.nonmanifold_edges + c.topo.misoriented_edges, 0u);
      const TriMesh q = float32Welded(c.r.mesh);
      EXPECT_EQ(q.triangles.size(), c.r.mesh.triangles.size()) << "float32 collapses";
      const MeshTopology t = analyzeTopology(q);
      EXPECT_TRUE(t.closed() && t.oriented()) << n << " " << gf;
      EXPECT_LE(t.degenerate_triangles, c.topo.degenerate_triangles);
      for (const auto& sh : t.shells) EXPECT_TRUE(sh.is_void);
      EXPECT_EQ(t.shells.size(), c.r.cavities);
      std::printf("N %d ghosts %.1f adaptivity %.0f: cells %zu cavities %zu colours %zu tris %zu "
                  "(%.1f/cell) fallbacks %zu dev %.3f\n",
                  n, gf, ad, c.r.carved_cells, c.r.cavities, c.r.colours, c.r.triangles,
                  double(c.r.triangles) / c.r.carved_cells, c.r.fallbacks,
                  c.r.max_deviation_samples);
    }
  }
}

// Every value and active state (tiles included) and the same tree layout.
void expectSameGrid(const openvdb::FloatGrid& a, const openvdb::FloatGrid& b) {
  EXPECT_EQ(a.background(), b.background());
  EXPECT_EQ(a.tree().leafCount(), b.tree().leafCount());
  EXPECT_EQ(a.activeVoxelCount(), b.activeVoxelCount());
  EXPECT_EQ(a.tree().activeTileCount(), b.tree().activeTileCount());
  size_t n = 0, diff = 0;
  auto bacc = b.getConstAccessor();
  for (auto it = a.cbeginValueAll(); it; ++it, ++n) {
    const openvdb::Coord c = it.getCoord();
    if (*it != bacc.getValue(c) || it.isValueOn() != bacc.isValueOn(c) ||
        (it.isVoxelValue() != (bacc.getValueDepth(c) == int(openvdb::FloatTree::DEPTH) - 1)))
      ++diff;
  }
  size_t nb = 0;
  for (auto it = b.cbeginValueAll(); it; ++it) ++nb;
  EXPECT_EQ(n, nb);
  EXPECT_EQ(diff, 0u);
}

TEST(Voids, ViewingGridFromTheColoursEqualsOneFillOfAllVoids) {
  // The viewing grid is merged from the colours' fills while they are meshed; with
  // build_mesh = false it is one fill of all voids. Dithered blocks have many colours of
  // cavities a few samples apart (the case where a wall of one colour is a void of another).
  int cases = 0;
  for (int n : {4, 8}) {
    for (double gf : {0.3, 0.6}) {
      Structure s = ditheredBlock(10, 10, 10, 7, 0.127, gf);
      snapSmallVoids(&s, 0.127, 2.0 / n);
      VoidMeshOptions o;
      o.samples_per_cell = n;
      VoidMeshOptions direct = o;
      direct.build_mesh = false;
      const VoidMeshResult a = meshVoids(s, o), b = meshVoids(s, direct);
      ASSERT_TRUE(a.grid && b.grid);
      ASSERT_GT(a.colours, 5u);
      SCOPED_TRACE("N " + std::to_string(n) + " ghosts " + std::to_string(gf));
      expectSameGrid(*a.grid, *b.grid);
      ++cases;
    }
  }
  for (unsigned seed : {1u, 2u, 3u}) {
    const Structure s = randomBlock(6, seed, 0.1 * seed);
    VoidMeshOptions direct;
    direct.build_mesh = false;
    const VoidMeshResult a = meshVoids(s), b = meshVoids(s, direct);
    ASSERT_TRUE(a.grid && b.grid);
    SCOPED_TRACE("seed " + std::to_string(seed));
    expectSameGrid(*a.grid, *b.grid);
    ++cases;
  }
  EXPECT_EQ(cases, 7);
}

TEST(Voids, DefaultAdaptivityZeroNeedsNoFallbackAndStaysCompact) {
  // The default (adaptivity 0) meshes dithered structures in its first try, its volume is the
  // predicted one at least as closely as adaptivity 1's, its vertices lie no farther from the
  // boxes, and after the planar simplification it has at most 5 % more triangles (measured
  // here: -2 % to +1.4 %; on the shipped samples it has fewer, docs/method.md section 13).
  EXPECT_EQ(VoidMeshOptions().adaptivity, 0.0);
  for (int n : {4, 8}) {
    for (double gf : {0.3, 0.6}) {
      SCOPED_TRACE("N " + std::to_string(n) + " ghosts " + std::to_string(gf));
      Structure s = ditheredBlock(10, 10, 10, 7, 0.127, gf);
      snapSmallVoids(&s, 0.127, 2.0 / n);
      VoidMeshOptions zero;
      zero.samples_per_cell = n;
      zero.build_grid = false;
      VoidMeshOptions one = zero;
      one.adaptivity = 1.0;
      const Checked a = run(s, zero), b = run(s, one);
      expectGoodShells(a);
      EXPECT_EQ(a.r.fallbacks, 0u);
      EXPECT_EQ(a.r.cavities, b.r.cavities);
      EXPECT_LE(double(a.r.triangles), 1.05 * double(b.r.triangles));
      EXPECT_LE(std::abs(a.volume - a.r.predicted.v),
                std::abs(b.volume - b.r.predicted.v) + 1e-6 * a.r.predicted.v);
      EXPECT_LE(maxVertexDeviation(s, a.r.mesh, n), maxVertexDeviation(s, b.r.mesh, n) + 1e-9);
      std::printf("N %d ghosts %.1f: triangles %zu at adaptivity 0, %zu at 1; fallbacks %zu, "
                  "%zu; volume %.4f, %.4f (predicted %.4f)\n", n, gf, a.r.triangles,
                  b.r.triangles, a.r.fallbacks, b.r.fallbacks, a.volume, b.volume,
                  a.r.predicted.v);
    }
  }
}

TEST(Voids, PlanarSimplificationKeepsTheSurface) {
  // Same structure meshed with and without simplification: the simplified mesh uses a subset
  // of the points, encloses the same volume and first moments (the surface did not move), has
  // the same closed shells, and fewer triangles (adaptivity 1 already merges flat quads; the
  // rest of the saving is at steps, creases and merged cavities).
  for (int n : {4, 8}) {
    Structure s = ditheredBlock(8, 8, 8, 11, 0.127, 0.5);
    snapSmallVoids(&s, 0.127, 2.0 / n);  // as carve does
    VoidMeshOptions o;
    o.samples_per_cell = n;
    o.build_grid = false;
    VoidMeshOptions plain = o;
    plain.simplify = false;
    const Checked a = run(s, o), b = run(s, plain);
    expectGoodShells(a);
    expectGoodShells(b);
    EXPECT_EQ(a.topo.shells.size(), b.topo.shells.size());
    EXPECT_EQ(a.r.cavities, b.r.cavities);
    // Both meshes are float32-rounded (mm); different triangulations of one surface then
    // differ by rounding only: 1e-6 relative, and 1e-6 of volume x block size for moments.
    EXPECT_NEAR(a.volume, b.volume, 1e-6 * b.volume);
    const Moments ma = meshMoments(a.r.mesh), mb = meshMoments(b.r.mesh);
    EXPECT_LT((ma.p - mb.p).norm(), 1e-6 * b.volume * 8 * kEdgeMm);
    EXPECT_LT(double(a.r.triangles), 0.75 * double(b.r.triangles))
        << a.r.triangles << " vs " << b.r.triangles;
    std::set<std::array<double, 3>> pts;
    for (const auto& p : b.r.mesh.vertices) pts.insert({p.x(), p.y(), p.z()});
    for (const auto& p : a.r.mesh.vertices) EXPECT_TRUE(pts.count({p.x(), p.y(), p.z()}));
    EXPECT_LE(maxVertexDeviation(s, a.r.mesh, n), 0.5);
    std::printf("N %d: cells %zu triangles %zu simplified, %zu plain (%.1f vs %.1f per cell)\n", n,
                a.r.carved_cells, a.r.triangles, b.r.triangles,
                double(a.r.triangles) / a.r.carved_cells, double(b.r.triangles) / b.r.carved_cells);
  }
}

TEST(Voids, CombFinsAreIntactAtTauMin) {
  // Comb-shaped cavity (dither-like offsets: open faces 0, every other wall tau_min): a spine
  // row y = 0 of 4 cells open along x, each opened to its tooth at y = 1; the teeth are NOT
  // opened to each other, so fins of thickness 2 tau_min stand at x = 1, 2, 3 inside the one
  // cavity (2 tau_min N = 2.03 samples at N = 8).
  const double tau = 0.127;
  for (int n : {8, 16}) for (double ad : {0.0, 1.0}) {
    SCOPED_TRACE("N " + std::to_string(n) + " adaptivity " + std::to_string(ad));
    Structure s = Structure::uniform(makeGrid(block(4, 2, 1)), tau);
    for (int i = 0; i < 4; ++i) {
      if (i < 3) openFace(&s, Ijk(i, 0, 0), 0);
      openFace(&s, Ijk(i, 0, 0), 1);
    }
    VoidMeshOptions o;
    o.samples_per_cell = n;
    o.adaptivity = ad;
    const Checked c = run(s, o);
    expectGoodShells(c);
    EXPECT_EQ(c.r.cavities, 1u);
    ASSERT_EQ(c.topo.shells.size(), 1u);
    EXPECT_LE(maxVertexDeviation(s, c.r.mesh, n), 0.5);
    const double half = 0.5 / n;  // half a sample, lattice units
    // Fin faces at x = f -+ tau for y in [1, 2 - tau] (the teeth open onto the spine at y = 1),
    // z in [tau, 1 - tau]: on both faces
    // of every fin the triangles lying in that plane cover the face's area (lattice units; a
    // hole or a ragged fin would not), and no vertex lies inside a fin.
    for (int f = 1; f <= 3; ++f) {
      double area[2] = {0.0, 0.0};
      for (const auto& t : c.r.mesh.triangles) {
        Eigen::Vector3d u[3];
        for (int k = 0; k < 3; ++k) u[k] = s.grid->geom.toLattice(c.r.mesh.vertices[t[k]]);
        for (int side = 0; side < 2; ++side) {
          const double plane = side == 0 ? f - tau : f + tau;
          bool on = true;
          for (int k = 0; k < 3; ++k) on = on && std::abs(u[k].x() - plane) <= 1e-6;
          if (on) area[side] += 0.5 * std::abs((u[1] - u[0]).cross(u[2] - u[0]).x());
        }
      }
      const double want = (1.0 - tau) * (1.0 - 2.0 * tau);
      EXPECT_NEAR(area[0], want, 1e-6) << "left face of fin " << f;
      EXPECT_NEAR(area[1], want, 1e-6) << "right face of fin " << f;
      for (const auto& p : c.r.mesh.vertices) {
        const Eigen::Vector3d u = s.grid->geom.toLattice(p);
        if (u.y() < 1.0 + tau + half || u.y() > 2.0 - tau - half) continue;
        EXPECT_FALSE(std::abs(u.x() - f) < tau - half) << "vertex inside fin " << f << ": "
                                                       << u.transpose();
      }
    }
    double vmin, vmax;
    volumeBounds(s, n, &vmin, &vmax);
    EXPECT_GT(c.volume, vmin);
    EXPECT_LT(c.volume, vmax);
    // Float32 form closed too.
    const MeshTopology t = analyzeTopology(float32Welded(c.r.mesh));
    EXPECT_TRUE(t.closed() && t.oriented());
    std::printf("comb N %d adaptivity %.0f: tris %zu (%.1f/cell) fallbacks %zu dev %.3f vol %.4f "
                "pred %.4f\n", n, ad, c.r.triangles, double(c.r.triangles) / c.r.carved_cells, c.r.fallbacks,
                c.r.max_deviation_samples, c.volume, c.r.predicted.v);
  }
}

// Local sample density: at N = 8 with min_samples_per_cell 4, a colour whose walls are thick
// enough is meshed at 4, one with a thin wall at 8; the mesh is exact either way (the volume
// of the boxes, vertices on them) and the same at 1 and 2 threads.
TEST(Voids, LocalSampleDensityKeepsThinWallsFineAndMeshesTheRestCoarse) {
  // Cavity A, a U in cells (0..1, 0..1, 0): (0,0)-(1,0), (0,1)-(1,1) and (0,0)-(0,1) opened; the
  // face (1,0)-(1,1) keeps a wall of 0.1 + 0.1 (0.4 samples a side at N = 4: the rows next to
  // the face would lie in the voids; 0.8 at N = 8). Cavity B: cell (2,0,0), next to A, so of
  // another colour; its walls face solid cells or A.
  Structure s = Structure::uniform(makeGrid(block(3, 2, 1)), 0.2);
  s.off[size_t(s.grid->find(Ijk(2, 1, 0)))].fill(0.5);
  openFace(&s, Ijk(0, 0, 0), 0);
  openFace(&s, Ijk(0, 1, 0), 0);
  openFace(&s, Ijk(0, 0, 0), 1);
  s.off[size_t(s.grid->find(Ijk(1, 0, 0)))][3] = 0.1;
  s.off[size_t(s.grid->find(Ijk(1, 1, 0)))][2] = 0.1;
  VoidMeshOptions o;
  o.samples_per_cell = 8;
  o.min_samples_per_cell = 4;
  VoidMeshResult one;
  {
    tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = meshVoids(s, o);
  }
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 2);
  const Checked c = run(s, o);
  expectGoodShells(c);
  EXPECT_EQ(c.r.cavities, 2u);
  EXPECT_EQ(c.r.colours, 2u);
  EXPECT_EQ(c.r.coarse_colours, 1u);
  EXPECT_EQ(c.r.grid_samples_per_cell, 4);
  EXPECT_EQ(c.topo.shells.size(), 2u);
  EXPECT_LE(maxVertexDeviation(s, c.r.mesh, 8), 0.5);
  EXPECT_LE(c.r.max_deviation_samples, 0.5);
  // Exact: a missing wall (0.04 of a cell's volume) or box would show here.
  EXPECT_NEAR(c.volume, c.r.predicted.v, 1e-6 * c.r.predicted.v);
  // Without the rule's wall test the U would be meshed at 4 and lose its wall.
  VoidMeshOptions all4 = o;
  all4.samples_per_cell = 4;
  all4.min_samples_per_cell = 0;
  const Checked c4 = run(s, all4);
  EXPECT_GT(std::abs(c4.volume - c4.r.predicted.v), 0.01 * c4.r.predicted.v);
  // The same bytes at 1 and 2 threads, the mixed viewing grid included.
  EXPECT_EQ(one.mesh.vertices, c.r.mesh.vertices);
  EXPECT_EQ(one.mesh.triangles, c.r.mesh.triangles);
  ASSERT_TRUE(one.grid && c.r.grid);
  expectSameGrid(*one.grid, *c.r.grid);
  const openvdb::Int32Metadata::ConstPtr meta =
      c.r.grid->getMetadata<openvdb::Int32Metadata>("sfcarve_samples_per_cell");
  ASSERT_TRUE(meta);
  EXPECT_EQ(meta->value(), 4);
  // Off (0, or M >= N): every colour at N.
  o.min_samples_per_cell = 8;
  EXPECT_EQ(run(s, o).r.coarse_colours, 0u);
}

TEST(Voids, SnapSmallVoidsRoundsNarrowBoxes) {
  const double tauMin = 0.1, minWidth = 0.25;  // e.g. 2 samples at N = 8
  Structure s = Structure::uniform(makeGrid(block(6, 1, 1)), 0.2);
  s.off[0] = {0.2, 0.2, 0.2, 0.2, 0.2, 0.2};     // 0.6 wide: kept
  s.off[1] = {0.3, 0.5, 0.2, 0.2, 0.2, 0.2};     // 0.2 wide in x (>= 0.125): widened to 0.25
  s.off[2] = {0.45, 0.45, 0.2, 0.2, 0.2, 0.2};   // 0.1 wide (< 0.125): solid
  s.off[3] = {0.05, 0.5, 0.2, 0.2, 0.2, 0.2};    // a ghost (wall 0.05 <= tau_min): kept
  s.off[4] = {0.5, 0.5, 0.2, 0.2, 0.2, 0.2};     // already solid: kept
  s.off[5] = {0.2, 0.2, 0.4, 0.45, 0.2, 0.3};    // 0.15 wide in y: widened to 0.25
  EXPECT_EQ(snapSmallVoids(&s, tauMin, minWidth), 3u);
  EXPECT_EQ(s.off[0], (FaceOffsets{0.2, 0.2, 0.2, 0.2, 0.2, 0.2}));
  EXPECT_EQ(s.off[1], (FaceOffsets{0.375, 0.375, 0.2, 0.2, 0.2, 0.2}));
  EXPECT_EQ(s.off[2], (FaceOffsets{0.5, 0.5, 0.5, 0.5, 0.5, 0.5}));
  EXPECT_EQ(s.off[3], (FaceOffsets{0.05, 0.5, 0.2, 0.2, 0.2, 0.2}));
  EXPECT_EQ(s.off[4], (FaceOffsets{0.5, 0.5, 0.2, 0.2, 0.2, 0.2}));
  EXPECT_EQ(s.off[5], (FaceOffsets{0.2, 0.2, 0.375, 0.375, 0.2, 0.3}));
  // Widening would leave walls of 0.5 (1 - 0.25) = 0.375 <= tau_min 0.4: solid instead.
  Structure t = Structure::uniform(makeGrid({Ijk(0, 0, 0)}), 0.2);
  t.off[0] = {0.41, 0.42, 0.41, 0.41, 0.41, 0.41};  // 0.17 wide, all walls > 0.4
  EXPECT_EQ(snapSmallVoids(&t, 0.4, minWidth), 1u);
  EXPECT_EQ(t.off[0], (FaceOffsets{0.5, 0.5, 0.5, 0.5, 0.5, 0.5}));
  EXPECT_EQ(snapSmallVoids(&s, tauMin, minWidth), 0u);  // idempotent
}

TEST(Voids, AutoSamplesPerCellGivesTheThinnestWallOneAndAHalfSamples) {
  EXPECT_EQ(autoSamplesPerCell(0.2), 4);      // 2 tau N = 1.6 at N = 4
  EXPECT_EQ(autoSamplesPerCell(0.1875), 4);   // exactly 1.5
  EXPECT_EQ(autoSamplesPerCell(0.18), 8);     // 1.44 at 4, 2.88 at 8
  EXPECT_EQ(autoSamplesPerCell(0.09375), 8);  // exactly 1.5 at 8
  EXPECT_EQ(autoSamplesPerCell(0.09), 16);
  EXPECT_EQ(autoSamplesPerCell(0.01), 16);    // 16 even when it gives less than 1.5
}

TEST(Voids, EmptyAndInvalid) {
  Structure s = Structure::uniform(makeGrid(block(2, 1, 1)), 0.5);
  const auto r = meshVoids(s);
  EXPECT_EQ(r.carved_cells, 0u);
  EXPECT_TRUE(r.mesh.empty());
  EXPECT_EQ(r.shells, 0u);
  VoidMeshOptions o;
  std::string err;
  EXPECT_TRUE(o.IsValid(&err));
  o.samples_per_cell = 1;
  EXPECT_FALSE(o.IsValid(&err));
  EXPECT_THROW(meshVoids(s, o), Error);
  o = VoidMeshOptions();
  o.adaptivity = 1.5;
  EXPECT_FALSE(o.IsValid(&err));
  s.off[0][0] = -0.1;
  EXPECT_THROW(meshVoids(s), Error);
}

}  // namespace
}  // namespace sfcarve
