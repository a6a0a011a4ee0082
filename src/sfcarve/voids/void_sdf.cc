// Void SDF: boxes, exact union SDF fill, edge crossings, sharp-feature snapping, extraction.
#include "sfcarve/voids/void_sdf.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <limits>
#include <numeric>

#if defined(SFCARVE_OPENVDB_LIBRARY_INSTANCES) && defined(OPENVDB_USE_EXPLICIT_INSTANTIATION)
// The sanitizer build (CMakeLists.txt, SFCARVE_OPENVDB_LIBRARY_INSTANCES): OpenVDB's library holds
// VolumeToMesh::operator() for FloatGrid (its explicit instantiation of volumeToMesh,
// VolumeToMesh.h, instantiates it); declared extern, this file does not compile a copy of its own
// (about 45 s less CPU). A Release build compiles its own at -O3: about 15 % faster void meshing
// than the library's copy.
extern template void openvdb::tools::VolumeToMesh::operator()<openvdb::FloatGrid>(
    const openvdb::FloatGrid&);
#endif

namespace sfcarve {

bool VoidContext::gather(const Ijk& c, int filter, std::vector<IndexBox>* boxes,
                         std::vector<IndexBox>* walls) const {
  boxes->clear();
  walls->clear();
  for (int dz = -ring; dz <= ring; ++dz)
    for (int dy = -ring; dy <= ring; ++dy)
      for (int dx = -ring; dx <= ring; ++dx) {
        const Ijk m = c + Ijk(dx, dy, dz);
        const int32_t id = grid->find(m);
        IndexBox cell;
        for (int a = 0; a < 3; ++a) {
          cell.lo[a] = double(n) * m[a];
          cell.hi[a] = double(n) * (m[a] + 1);
        }
        const bool in = id >= 0 && hollow[id] && (filter < 0 || colour[id] == filter);
        if (!in) {
          walls->push_back(cell);
          continue;
        }
        const IndexBox& b = box[id];
        boxes->push_back(b);
        for (int a = 0; a < 3; ++a) {  // the wall slabs of this cell: cell minus box
          if (b.lo[a] > cell.lo[a]) {
            IndexBox w = cell;
            w.hi[a] = b.lo[a];
            walls->push_back(w);
          }
          if (b.hi[a] < cell.hi[a]) {
            IndexBox w = cell;
            w.lo[a] = b.hi[a];
            walls->push_back(w);
          }
        }
      }
  return !boxes->empty();
}

double VoidContext::sdf(const double x[3], const std::vector<IndexBox>& boxes,
                        const std::vector<IndexBox>& walls) {
  double out = std::numeric_limits<double>::infinity();
  for (const IndexBox& b : boxes) out = std::min(out, sqDist(x, b));
  if (out > 0.0) return std::sqrt(out);
  double in = std::numeric_limits<double>::infinity();
  for (const IndexBox& w : walls) {
    in = std::min(in, sqDist(x, w));
    if (in == 0.0) break;
  }
  return -std::sqrt(in);
}

VoidContext makeVoidContext(const Structure& s, int n, double band_samples) {
  VoidContext ctx;
  ctx.grid = s.grid.get();
  ctx.n = n;
  ctx.band = band_samples;
  ctx.ring = int(std::ceil(band_samples / n));
  const size_t nc = s.grid->size();
  ctx.hollow.assign(nc, 0);
  ctx.box.resize(nc);
  ctx.colour.assign(nc, -1);
  for (size_t id = 0; id < nc; ++id) {
    if (!s.hasVoid(id)) continue;
    ctx.hollow[id] = 1;
    const auto& o = s.off[id];
    const Ijk& c = s.grid->cells[id];
    for (int a = 0; a < 3; ++a) {
      const double lo = c[a] + o[2 * a], hi = c[a] + 1.0 - o[2 * a + 1];
      ctx.box[id].lo[a] = n * lo;
      ctx.box[id].hi[a] = n * hi;
    }
  }
  return ctx;
}

Moments voidBoxMoments(const Structure& s) {
  const CellGrid& grid = *s.grid;
  const LatticeGeometry& geom = grid.geom;
  const double detA = std::abs(geom.det());
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  if (grid.size() > 0) {
    ref = geom.toWorld((grid.box_lo.cast<double>() + 0.5 * grid.box_dims.cast<double>()));
  }
  Moments q;  // moments of p - ref
  for (size_t id = 0; id < grid.size(); ++id) {
    if (!s.hasVoid(id)) continue;
    const auto& o = s.off[id];
    const Ijk& c = grid.cells[id];
    Eigen::Vector3d w, mid;
    for (int a = 0; a < 3; ++a) {
      const double lo = c[a] + o[2 * a], hi = c[a] + 1.0 - o[2 * a + 1];
      w[a] = hi - lo;
      mid[a] = 0.5 * (lo + hi);
    }
    const double v = detA * w.prod();
    const Eigen::Vector3d cq = geom.toWorld(mid) - ref;
    q.v += v;
    q.p += v * cq;
    q.pp += v * (cq * cq.transpose() +
                 geom.A * (w.cwiseProduct(w) / 12.0).asDiagonal() * geom.A.transpose());
  }
  Moments m;
  m.v = q.v;
  m.p = q.p + q.v * ref;
  m.pp = q.pp + q.p * ref.transpose() + ref * q.p.transpose() + q.v * ref * ref.transpose();
  return m;
}

bool insideSample(const VoidContext& ctx, int filter, const int v[3]) {
  const int n = ctx.n;
  Ijk c;
  for (int a = 0; a < 3; ++a) c[a] = floorDiv(v[a], n);
  const int32_t id = ctx.grid->find(c);
  if (id < 0 || !ctx.hollow[id] || (filter >= 0 && ctx.colour[id] != filter)) return false;
  const IndexBox& b = ctx.box[id];
  for (int a = 0; a < 3; ++a) {
    const double x = v[a] + kSampleShift;
    if (!(b.lo[a] < x && x < b.hi[a])) return false;
  }
  return true;
}

double edgeCrossing(const VoidContext& ctx, int filter, const int in[3], int a, int dir) {
  const int n = ctx.n;
  Ijk c;
  for (int k = 0; k < 3; ++k) c[k] = floorDiv(in[k], n);
  const double x0 = in[a] + kSampleShift, x1 = x0 + dir;
  auto clampT = [&](double t) { return dir > 0 ? std::min(std::max(t, x0), x1)
                                               : std::max(std::min(t, x0), x1); };
  const int32_t id = ctx.grid->find(c);
  if (id < 0) return x0;
  const IndexBox& b = ctx.box[id];
  const double exitT = dir > 0 ? b.hi[a] : b.lo[a];
  const double bnd = dir > 0 ? double(n) * (c[a] + 1) : double(n) * c[a];
  const bool reaches = dir > 0 ? exitT >= bnd : exitT <= bnd;
  if (!reaches || (dir > 0 ? x1 <= bnd : x1 >= bnd)) return clampT(exitT);
  Ijk d = c;
  d[a] += dir;
  const int32_t nid = ctx.grid->find(d);
  if (nid < 0 || !ctx.hollow[nid] || (filter >= 0 && ctx.colour[nid] != filter)) {
    return clampT(bnd);
  }
  const IndexBox& nb = ctx.box[nid];
  for (int k = 0; k < 3; ++k) {
    if (k == a) continue;
    const double x = in[k] + kSampleShift;
    if (!(nb.lo[k] < x && x < nb.hi[k])) return clampT(bnd);
  }
  const bool joins = dir > 0 ? nb.lo[a] <= bnd : nb.hi[a] >= bnd;
  if (!joins) return clampT(bnd);
  return clampT(dir > 0 ? nb.hi[a] : nb.lo[a]);
}

namespace {

// flags[(k * m + j) * m + i] = insideSample(ctx, filter, base + (i, j, k)) for i, j, k in
// [0, m), m <= 9, with one cell lookup per cell instead of one per sample.
void insideBlock(const VoidContext& ctx, int filter, const int base[3], int m, bool* flags) {
  const int n = ctx.n;
  int c0[3], nc[3], cell[3][9];
  double x[3][9];
  for (int a = 0; a < 3; ++a) {
    c0[a] = floorDiv(base[a], n);
    nc[a] = floorDiv(base[a] + m - 1, n) - c0[a] + 1;  // <= 6 (m <= 9, n >= 2)
    for (int i = 0; i < m; ++i) {
      cell[a][i] = floorDiv(base[a] + i, n) - c0[a];
      x[a][i] = base[a] + i + kSampleShift;
    }
  }
  const IndexBox* box[6 * 6 * 6];  // per cell: its box when hollow and of colour `filter`
  for (int k = 0; k < nc[2]; ++k)
    for (int j = 0; j < nc[1]; ++j)
      for (int i = 0; i < nc[0]; ++i) {
        const int32_t id = ctx.grid->find(Ijk(c0[0] + i, c0[1] + j, c0[2] + k));
        const bool in = id >= 0 && ctx.hollow[id] && (filter < 0 || ctx.colour[id] == filter);
        box[(k * 6 + j) * 6 + i] = in ? &ctx.box[id] : nullptr;
      }
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < m; ++i) {
        const IndexBox* b = box[(cell[2][k] * 6 + cell[1][j]) * 6 + cell[0][i]];
        flags[(k * m + j) * m + i] = b && b->lo[0] < x[0][i] && x[0][i] < b->hi[0] &&
                                     b->lo[1] < x[1][j] && x[1][j] < b->hi[1] &&
                                     b->lo[2] < x[2][k] && x[2][k] < b->hi[2];
      }
}

}  // namespace

Eigen::Vector3d snapVertex(const VoidContext& ctx, int filter, const Eigen::Vector3d& x,
                           int dmax, SnapInfo* info) {
  bool flags[9 * 9 * 9];
  for (int d = dmax; d >= 1; d /= 2) {
    int base[3];
    for (int a = 0; a < 3; ++a) base[a] = floorDiv(int(std::floor(x[a] - kSampleShift)), d) * d;
    const int m = d + 1;
    if (d > 1) {  // a merged region's coarse cube has a sign change at its corners
      int insideCorners = 0;
      for (int o = 0; o < 8; ++o) {
        const int p[3] = {base[0] + (o & 1) * d, base[1] + ((o >> 1) & 1) * d,
                          base[2] + ((o >> 2) & 1) * d};
        insideCorners += insideSample(ctx, filter, p);
      }
      if (insideCorners == 0 || insideCorners == 8) continue;
    }
    insideBlock(ctx, filter, base, m, flags);
    double sum[3] = {0, 0, 0}, lo[3], hi[3];
    int cnt[3] = {0, 0, 0};
    for (int k = 0; k < m; ++k)
      for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) {
          const int idx[3] = {i, j, k};
          const bool f0 = flags[(k * m + j) * m + i];
          for (int a = 0; a < 3; ++a) {
            if (idx[a] + 1 >= m) continue;
            int id2[3] = {i, j, k};
            id2[a] += 1;
            const bool f1 = flags[(id2[2] * m + id2[1]) * m + id2[0]];
            if (f0 == f1) continue;
            int in[3] = {base[0] + i, base[1] + j, base[2] + k};
            int dir = 1;
            if (!f0) {
              in[a] += 1;
              dir = -1;
            }
            const double t = edgeCrossing(ctx, filter, in, a, dir);
            if (cnt[a] == 0) lo[a] = hi[a] = t;
            lo[a] = std::min(lo[a], t);
            hi[a] = std::max(hi[a], t);
            sum[a] += t;
            ++cnt[a];
          }
        }
    if (cnt[0] + cnt[1] + cnt[2] == 0) continue;
    // All crossings on one plane: that plane exactly (a mean would round differently in
    // neighbouring regions and leave near-duplicate points). Several planes: their mean.
    Eigen::Vector3d y = x;
    for (int a = 0; a < 3; ++a) {
      if (cnt[a] == 0) continue;
      if (lo[a] == hi[a]) {
        y[a] = lo[a];
      } else {
        y[a] = sum[a] / cnt[a];
        info->step = true;
      }
    }
    for (int a = 0; a < 3; ++a) info->base[a] = base[a];
    info->d = d;
    return y;
  }
  return x;
}

double voidSurfaceDistance(const VoidContext& ctx, int filter, const Eigen::Vector3d& x,
                           std::vector<IndexBox>* boxes, std::vector<IndexBox>* walls) {
  const double p[3] = {x.x(), x.y(), x.z()};
  const int n = ctx.n;
  const Ijk c(floorDiv(int(std::floor(p[0])), n), floorDiv(int(std::floor(p[1])), n),
              floorDiv(int(std::floor(p[2])), n));
  if (!ctx.gather(c, filter, boxes, walls)) return std::numeric_limits<double>::infinity();
  return std::abs(VoidContext::sdf(p, *boxes, *walls));
}

double voidSurfaceDistance(const VoidContext& ctx, int filter, const Eigen::Vector3d& x,
                           SurfaceScratch* scratch) {
  const double p[3] = {x.x(), x.y(), x.z()};
  const int n = ctx.n;
  const Ijk c(floorDiv(int(std::floor(p[0])), n), floorDiv(int(std::floor(p[1])), n),
              floorDiv(int(std::floor(p[2])), n));
  if (!scratch->valid || scratch->filter != filter || scratch->cell != c) {
    scratch->has = ctx.gather(c, filter, &scratch->boxes, &scratch->walls);
    scratch->cell = c;
    scratch->filter = filter;
    scratch->valid = true;
  }
  if (!scratch->has) return std::numeric_limits<double>::infinity();
  return std::abs(VoidContext::sdf(p, scratch->boxes, scratch->walls));
}

namespace {

// Squared distance between two closed boxes (0 when they touch or overlap).
double sqDistBoxes(const IndexBox& p, const IndexBox& q) {
  double s = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = std::max(q.lo[a] - p.hi[a], p.lo[a] - q.hi[a]);
    if (d > 0.0) s += d * d;
  }
  return s;
}

// The pieces of `in` (in order) that may be nearer than the band to some sample in the box
// `samples`: a piece is left out only when sqDistBoxes(samples, piece) > band2, the squared band
// with a relative margin. Exactness: for a sample x in `samples` each axis term of sqDist(x, piece)
// is >= the same term of sqDistBoxes (one rounded subtraction each, rounding is monotone), so a
// left-out piece is farther than the band from x. VoidContext::sdf over the kept pieces then
// returns the same double when |sdf| < band (the minimiser is kept) and a value beyond the band
// on the same side otherwise (a min over fewer pieces is not smaller; an empty list gives
// +inf outside / -inf inside), which the fill stores identically (background / -band).
void keepNear(const IndexBox& samples, double band2, const std::vector<IndexBox>& in,
              std::vector<IndexBox>* out) {
  out->clear();
  for (const IndexBox& b : in)
    if (sqDistBoxes(samples, b) <= band2) out->push_back(b);
}

// Sub-block edge (samples) of the fill's distance-test pruning.
constexpr int kSub = 4;

}  // namespace

openvdb::FloatGrid::Ptr fillVoidGrid(const VoidContext& ctx, int filter, bool prune) {
  using openvdb::Coord;
  using LeafT = openvdb::FloatTree::LeafNodeType;
  const float bg = float(ctx.band);
  auto grid = openvdb::FloatGrid::create(bg);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);

  // Leaves touched by the band of some box, in increasing (x, y, z): marked in a dense array
  // over their bounding range (a few bytes per leaf of the box's range) instead of sorting
  // one entry per box and leaf.
  const auto leafRange = [&](size_t id, int lo[3], int hi[3]) {
    for (int a = 0; a < 3; ++a) {
      lo[a] = floorDiv(int(std::ceil(ctx.box[id].lo[a] - ctx.band - kSampleShift)), 8);
      hi[a] = floorDiv(int(std::floor(ctx.box[id].hi[a] + ctx.band - kSampleShift)), 8);
    }
  };
  const auto wanted = [&](size_t id) {
    return ctx.hollow[id] && (filter < 0 || ctx.colour[id] == filter);
  };
  int rlo[3] = {INT_MAX, INT_MAX, INT_MAX}, rhi[3] = {INT_MIN, INT_MIN, INT_MIN};
  size_t entries = 0;  // (box, leaf) pairs
  for (size_t id = 0; id < ctx.box.size(); ++id) {
    if (!wanted(id)) continue;
    int lo[3], hi[3];
    leafRange(id, lo, hi);
    size_t e = 1;
    for (int a = 0; a < 3; ++a) {
      rlo[a] = std::min(rlo[a], lo[a]);
      rhi[a] = std::max(rhi[a], hi[a]);
      e *= size_t(hi[a] - lo[a] + 1);
    }
    entries += e;
  }
  std::vector<std::array<int, 3>> origins;
  const size_t nx = rlo[0] <= rhi[0] ? size_t(rhi[0] - rlo[0] + 1) : 0,
               ny = nx ? size_t(rhi[1] - rlo[1] + 1) : 0, nz = nx ? size_t(rhi[2] - rlo[2] + 1) : 0;
  // Sparse over a large range (a few far-apart boxes): one entry per box and leaf, sorted;
  // else marks, index (x, y, z) -> (x ny + y) nz + z.
  const bool sparse = nx && double(nx) * double(ny) * double(nz) > 16.0 * double(entries) + 65536.0;
  std::vector<uint8_t> mark(sparse ? 0 : nx * ny * nz, 0);
  for (size_t id = 0; id < ctx.box.size(); ++id) {
    if (!wanted(id)) continue;
    int lo[3], hi[3];
    leafRange(id, lo, hi);
    for (int x = lo[0]; x <= hi[0]; ++x)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int z = lo[2]; z <= hi[2]; ++z) {
          if (sparse)
            origins.push_back({8 * x, 8 * y, 8 * z});
          else
            mark[(size_t(x - rlo[0]) * ny + size_t(y - rlo[1])) * nz + size_t(z - rlo[2])] = 1;
        }
  }
  if (sparse) {
    std::sort(origins.begin(), origins.end());
    origins.erase(std::unique(origins.begin(), origins.end()), origins.end());
  } else {
    for (size_t i = 0; i < mark.size(); ++i) {
      if (!mark[i]) continue;
      const int z = int(i % nz) + rlo[2], y = int(i / nz % ny) + rlo[1], x = int(i / nz / ny) + rlo[0];
      origins.push_back({8 * x, 8 * y, 8 * z});
    }
  }
  std::vector<LeafT*> leaves(origins.size());
  auto& tree = grid->tree();
  for (size_t i = 0; i < origins.size(); ++i) {
    leaves[i] = tree.touchLeaf(Coord(origins[i][0], origins[i][1], origins[i][2]));
  }

  const int n = ctx.n;
  const double band2 = ctx.band * ctx.band * (1.0 + 1e-9);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 8),
                    [&](const tbb::blocked_range<size_t>& r) {
    std::vector<IndexBox> boxes, walls, near_boxes, near_walls;
    for (size_t li = r.begin(); li != r.end(); ++li) {
      LeafT* leaf = leaves[li];
      const Coord o = leaf->origin();
      int clo[3], chi[3];
      for (int a = 0; a < 3; ++a) {
        clo[a] = floorDiv(o[a], n);
        chi[a] = floorDiv(o[a] + 7, n);
      }
      for (int cz = clo[2]; cz <= chi[2]; ++cz)
        for (int cy = clo[1]; cy <= chi[1]; ++cy)
          for (int cx = clo[0]; cx <= chi[0]; ++cx) {
            const Ijk c(cx, cy, cz);
            if (!ctx.gather(c, filter, &boxes, &walls)) continue;
            int vlo[3], vhi[3];
            for (int a = 0; a < 3; ++a) {
              vlo[a] = std::max(o[a], n * c[a]);
              vhi[a] = std::min(o[a] + 7, n * c[a] + n - 1);
            }
            // The cell's own box (when in this colour): a sample deeper than the band inside it
            // is deeper than the band inside the union (the complement lies outside the box).
            const int32_t cid = ctx.grid->find(c);
            const bool own = cid >= 0 && ctx.hollow[cid] &&
                             (filter < 0 || ctx.colour[cid] == filter);
            // Sub-blocks of up to kSub^3 samples, each with only the boxes and walls nearer
            // than the band to its samples (see keepNear): same values, fewer distance tests.
            int blo[3];
            for (blo[0] = vlo[0]; blo[0] <= vhi[0]; blo[0] += kSub)
              for (blo[1] = vlo[1]; blo[1] <= vhi[1]; blo[1] += kSub)
                for (blo[2] = vlo[2]; blo[2] <= vhi[2]; blo[2] += kSub) {
                  int bhi[3];
                  IndexBox sb;
                  for (int a = 0; a < 3; ++a) {
                    bhi[a] = std::min(vhi[a], blo[a] + kSub - 1);
                    sb.lo[a] = blo[a] + kSampleShift;
                    sb.hi[a] = bhi[a] + kSampleShift;
                  }
                  keepNear(sb, band2, boxes, &near_boxes);
                  keepNear(sb, band2, walls, &near_walls);
                  double x[3];
                  for (int vx = blo[0]; vx <= bhi[0]; ++vx) {
                    x[0] = vx + kSampleShift;
                    for (int vy = blo[1]; vy <= bhi[1]; ++vy) {
                      x[1] = vy + kSampleShift;
                      for (int vz = blo[2]; vz <= bhi[2]; ++vz) {
                        x[2] = vz + kSampleShift;
                        if (own) {
                          const IndexBox& b = ctx.box[cid];
                          double depth = std::numeric_limits<double>::infinity();
                          for (int a = 0; a < 3; ++a) {
                            depth = std::min(depth, std::min(x[a] - b.lo[a], b.hi[a] - x[a]));
                          }
                          if (depth >= ctx.band) {
                            leaf->setValueOff(LeafT::coordToOffset(Coord(vx, vy, vz)), -bg);
                            continue;
                          }
                        }
                        const double d = VoidContext::sdf(x, near_boxes, near_walls);
                        if (d >= ctx.band) continue;  // background
                        const openvdb::Index off = LeafT::coordToOffset(Coord(vx, vy, vz));
                        if (d <= -ctx.band) {
                          leaf->setValueOff(off, -bg);
                        } else {
                          leaf->setValueOn(off, float(d));
                        }
                      }
                    }
                  }
                }
          }
    }
  });
  if (prune) openvdb::tools::pruneLevelSet(tree);
  return grid;
}

void mergeVoidGridMin(openvdb::FloatGrid* dst, const openvdb::FloatGrid& src) {
  using LeafT = openvdb::FloatTree::LeafNodeType;
  auto& tree = dst->tree();
  for (auto it = src.tree().cbeginLeaf(); it; ++it) {
    const LeafT& s = *it;
    LeafT* d = tree.touchLeaf(s.origin());
    for (openvdb::Index i = 0; i < LeafT::SIZE; ++i) {
      const float sv = s.getValue(i), dv = d->getValue(i);
      if (sv < dv) {
        d->setValueOnly(i, sv);
        d->setActiveState(i, s.isValueOn(i));
      } else if (sv == dv && s.isValueOn(i)) {
        d->setActiveState(i, true);
      }
    }
  }
}

IndexMesh extractIndexMesh(const openvdb::FloatGrid& grid, double adaptivity,
                           const openvdb::BoolTree::ConstPtr& no_merge) {
  openvdb::tools::VolumeToMesh mesher(0.0, adaptivity, true);
  if (no_merge) mesher.setAdaptivityMask(no_merge);
  mesher(grid);
  // The mesher's own point list and polygon pools are read in place (no copies).
  const size_t npts = mesher.pointListSize();
  const openvdb::Vec3s* pts = mesher.pointList().get();
  const size_t npools = mesher.polygonPoolListSize();
  const openvdb::tools::PolygonPool* pools = mesher.polygonPoolList().get();

  // Exact-duplicate points -> representative (lowest index with that position).
  std::vector<uint32_t> order(npts);
  std::iota(order.begin(), order.end(), 0u);
  auto less = [&](uint32_t a, uint32_t b) {
    const auto &p = pts[a], &q = pts[b];
    if (p[0] != q[0]) return p[0] < q[0];
    if (p[1] != q[1]) return p[1] < q[1];
    if (p[2] != q[2]) return p[2] < q[2];
    return a < b;
  };
  tbb::parallel_sort(order.begin(), order.end(), less);  // a total order (ties: index)
  std::vector<uint32_t> rep(npts);
  for (size_t i = 0; i < order.size(); ++i) {
    if (i > 0 && pts[order[i]] == pts[order[i - 1]]) {
      rep[order[i]] = rep[order[i - 1]];
    } else {
      rep[order[i]] = order[i];
    }
  }

  IndexMesh m;
  std::vector<int32_t> newIndex(npts, -1);
  auto emit = [&](uint32_t a, uint32_t b, uint32_t c) {
    a = rep[a];
    b = rep[b];
    c = rep[c];
    if (a == b || b == c || c == a) return;
    std::array<int32_t, 3> t;
    const uint32_t v[3] = {a, b, c};  // volumeToMesh (level set) already faces into the void
    for (int k = 0; k < 3; ++k) {
      int32_t& ni = newIndex[v[k]];
      if (ni < 0) {
        ni = int32_t(m.xs.size());
        m.xs.emplace_back(pts[v[k]][0] + kSampleShift, pts[v[k]][1] + kSampleShift,
                          pts[v[k]][2] + kSampleShift);
      }
      t[k] = ni;
    }
    m.tris.push_back(t);
  };
  size_t nq = 0, nt = 0;
  for (size_t pi = 0; pi < npools; ++pi) {
    nq += pools[pi].numQuads();
    nt += pools[pi].numTriangles();
  }
  m.tris.reserve(2 * nq + nt);
  for (size_t pi = 0; pi < npools; ++pi) {  // all quads (pool order), then all triangles
    for (size_t i = 0; i < pools[pi].numQuads(); ++i) {
      const openvdb::Vec4I& q = pools[pi].quad(i);
      emit(q[0], q[1], q[2]);
      emit(q[0], q[2], q[3]);
    }
  }
  for (size_t pi = 0; pi < npools; ++pi) {
    for (size_t i = 0; i < pools[pi].numTriangles(); ++i) {
      const openvdb::Vec3I& t = pools[pi].triangle(i);
      emit(t[0], t[1], t[2]);
    }
  }
  return m;
}

}  // namespace sfcarve
