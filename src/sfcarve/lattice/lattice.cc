#include "sfcarve/lattice/lattice.h"

#include <openvdb/tools/Interpolation.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <chrono>
#include <cmath>

#include "sfcarve/core/error.h"

namespace sfcarve {

bool LatticeOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!std::isfinite(cell_mm) || cell_mm < 0) return fail("LatticeOptions::cell_mm must be >= 0 mm (0 = automatic)");
  if (!std::isfinite(alpha_deg) || !(alpha_deg > 0.0 && alpha_deg <= 60.0))
    return fail("LatticeOptions::alpha_deg must be in (0, 60] degrees");
  if (max_depth < 0 || max_depth > 6) return fail("max_depth must be in [0, 6]");
  return true;
}

double autoCellSize(double volume, double alpha_deg, double target) {
  const LatticeGeometry unit = LatticeGeometry::make(1.0, alpha_deg);
  double l = std::cbrt(std::abs(volume) / (target * std::abs(unit.det())));
  if (!(l > 0) || !std::isfinite(l)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(l)) - 1);
  return std::round(l / p) * p;
}

double cellCircumradius(const LatticeGeometry& g) {
  double r = 0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d u((c & 1) - 0.5, ((c >> 1) & 1) - 0.5, ((c >> 2) & 1) - 0.5);
    r = std::max(r, (g.A * u).norm());
  }
  return r;
}

namespace {

using Sampler = openvdb::tools::GridSampler<openvdb::FloatGrid::ConstAccessor,
                                            openvdb::tools::BoxSampler>;

struct Classifier {
  const LatticeGeometry& g;
  double radius;   // circumradius of a unit cell, mm
  double margin;   // trilinear interpolation error bound, mm
  int max_depth;

  // Sub-box of lattice space with lowest corner u and side `size` (lattice units).
  bool inside(const Sampler& s, const Eigen::Vector3d& u, double size, int depth) const {
    const Eigen::Vector3d c = g.toWorld(u + Eigen::Vector3d::Constant(0.5 * size));
    const double v = s.wsSample(openvdb::Vec3d(c.x(), c.y(), c.z()));
    const double r = radius * size;
    if (v + r + margin < 0) return true;   // whole sub-box inside (1-Lipschitz bound)
    if (v >= 0) return false;              // the centre itself is outside (approx.)
    if (depth >= max_depth) return false;  // unresolved: conservative
    const double h = 0.5 * size;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d o(k & 1 ? h : 0, k & 2 ? h : 0, k & 4 ? h : 0);
      if (!inside(s, u + o, h, depth + 1)) return false;
    }
    return true;
  }
};

}  // namespace

LatticeResult classifyCells(const openvdb::FloatGrid& interior, const LatticeOptions& o,
                            const RunContext& run) {
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  if (o.cell_mm <= 0) throwError(ErrorCode::kBadOptions, "classifyCells needs a cell size");
  const auto t0 = std::chrono::steady_clock::now();
  LatticeResult res;
  // World bounding box of the interior region (voxels and tiles with value < 0, active or
  // not): the leaves' boxes in parallel, then the tiles (few); a union of boxes, so the order
  // does not matter.
  openvdb::CoordBBox ibox;
  const openvdb::FloatTree& tree = interior.tree();
  {
    openvdb::tree::LeafManager<const openvdb::FloatTree> leaves(tree);
    std::vector<openvdb::CoordBBox> boxes(leaves.leafCount());  // default: empty
    leaves.foreach([&](const openvdb::FloatTree::LeafNodeType& leaf, size_t i) {
      for (auto v = leaf.cbeginValueAll(); v; ++v)
        if (*v < 0) boxes[i].expand(v.getCoord());
    });
    for (const openvdb::CoordBBox& b : boxes)
      if (!b.empty()) ibox.expand(b);
    auto tiles = tree.cbeginValueAll();
    tiles.setMaxDepth(openvdb::FloatTree::ValueAllCIter::LEAF_DEPTH - 1);  // tiles only
    for (; tiles; ++tiles) {
      if (*tiles >= 0) continue;
      openvdb::CoordBBox b;
      tiles.getBoundingBox(b);
      ibox.expand(b);
    }
  }
  const bool any = !ibox.empty();
  auto grid = std::make_shared<CellGrid>();
  res.grid = grid;
  if (!any) {
    grid->geom = LatticeGeometry::make(o.cell_mm, o.alpha_deg);
    grid->rebuildLookup();
    return res;
  }
  const auto& xf = interior.transform();
  const openvdb::Vec3d wlo = xf.indexToWorld(ibox.min().asVec3d() - openvdb::Vec3d(0.5));
  const openvdb::Vec3d whi = xf.indexToWorld(ibox.max().asVec3d() + openvdb::Vec3d(0.5));
  const Eigen::Vector3d lo(wlo.x(), wlo.y(), wlo.z()), hi(whi.x(), whi.y(), whi.z());
  grid->geom = LatticeGeometry::make(o.cell_mm, o.alpha_deg, lo);
  const LatticeGeometry& g = grid->geom;
  // Lattice-space bounds of the world box.
  Eigen::Vector3d ulo = Eigen::Vector3d::Constant(1e300), uhi = -ulo;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(), c & 4 ? hi.z() : lo.z());
    const Eigen::Vector3d u = g.toLattice(p);
    ulo = ulo.cwiseMin(u);
    uhi = uhi.cwiseMax(u);
  }
  const Ijk clo(int(std::floor(ulo.x())), int(std::floor(ulo.y())), int(std::floor(ulo.z())));
  const Ijk chi(int(std::ceil(uhi.x())), int(std::ceil(uhi.y())), int(std::ceil(uhi.z())));
  const int nk = chi.z() - clo.z();
  res.candidates = size_t(chi.x() - clo.x()) * size_t(chi.y() - clo.y()) * size_t(nk);
  const double voxel = interior.voxelSize()[0];
  const Classifier cls{g, cellCircumradius(g), 0.5 * std::sqrt(3.0) * voxel, o.max_depth};
  // Quick reject: a cell whose centre lies in a region with no interior nearby.
  std::vector<std::vector<Ijk>> slabs(size_t(std::max(nk, 0)));
  tbb::parallel_for(tbb::blocked_range<int>(0, nk, 1), [&](const tbb::blocked_range<int>& r) {
    openvdb::FloatGrid::ConstAccessor acc = interior.getConstAccessor();
    Sampler s(acc, interior.transform());
    for (int kk = r.begin(); kk != r.end(); ++kk) {
      run.throwIfCancelled();
      const int k = clo.z() + kk;
      auto& out = slabs[size_t(kk)];
      for (int j = clo.y(); j < chi.y(); ++j)
        for (int i = clo.x(); i < chi.x(); ++i)
          if (cls.inside(s, Eigen::Vector3d(i, j, k), 1.0, 0)) out.emplace_back(i, j, k);
    }
  });
  for (auto& sl : slabs) grid->cells.insert(grid->cells.end(), sl.begin(), sl.end());
  // rebuildLookup()'s order, sorted in parallel (the cells are distinct: the same result).
  tbb::parallel_sort(grid->cells.begin(), grid->cells.end(), cellLess);
  grid->rebuildLookup();
  res.carvable_volume_mm3 = double(grid->size()) * std::abs(g.det());
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace sfcarve
