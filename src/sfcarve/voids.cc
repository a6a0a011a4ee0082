// Voids to mesh: exact union-of-boxes SDF on the sheared grid, per-colour volumeToMesh.
#include "sfcarve/voids.h"

#include <openvdb/tools/Prune.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <sstream>
#include <unordered_map>
#include <vector>

#include "sfcarve/error.h"
#include "sfcarve/topology.h"
#include "sfcarve/union_find.h"

namespace sfcarve {
namespace {

using Clock = std::chrono::steady_clock;
double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Floor division for possibly negative a, b > 0.
inline int floorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// An axis-aligned box in index space (closed).
struct Box {
  double lo[3], hi[3];
};

// Squared Euclidean distance from x to the closed box (0 inside).
inline double sqDist(const double x[3], const Box& b) {
  double s = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double d = std::max(b.lo[a] - x[a], x[a] - b.hi[a]);
    if (d > 0.0) s += d * d;
  }
  return s;
}

// Everything derived from the structure that the fills and checks need.
struct VoidContext {
  const CellGrid* grid = nullptr;
  int n = 4;            // samples per cell
  double band = 3.0;    // narrow-band half width, index units
  int ring = 1;         // neighbourhood radius in cells covering the band
  std::vector<uint8_t> hollow;  // per cell id
  std::vector<Box> box;         // per cell id, index units (valid when hollow)
  std::vector<int32_t> colour;  // per cell id, -1 when not hollow

  // The boxes (in colour `filter`, or all when filter < 0) and the complement pieces within
  // `ring` cells of lattice cell c. Returns false when there is no box.
  bool gather(const Ijk& c, int filter, std::vector<Box>* boxes, std::vector<Box>* walls) const {
    boxes->clear();
    walls->clear();
    for (int dz = -ring; dz <= ring; ++dz)
      for (int dy = -ring; dy <= ring; ++dy)
        for (int dx = -ring; dx <= ring; ++dx) {
          const Ijk m = c + Ijk(dx, dy, dz);
          const int32_t id = grid->find(m);
          Box cell;
          for (int a = 0; a < 3; ++a) {
            cell.lo[a] = double(n) * m[a];
            cell.hi[a] = double(n) * (m[a] + 1);
          }
          const bool in = id >= 0 && hollow[id] && (filter < 0 || colour[id] == filter);
          if (!in) {
            walls->push_back(cell);
            continue;
          }
          const Box& b = box[id];
          boxes->push_back(b);
          for (int a = 0; a < 3; ++a) {  // the wall slabs of this cell: cell minus box
            if (b.lo[a] > cell.lo[a]) {
              Box w = cell;
              w.hi[a] = b.lo[a];
              walls->push_back(w);
            }
            if (b.hi[a] < cell.hi[a]) {
              Box w = cell;
              w.lo[a] = b.hi[a];
              walls->push_back(w);
            }
          }
        }
    return !boxes->empty();
  }

  // Exact signed distance (index units) to the union of `boxes` at x, given the complement
  // pieces `walls`: outside the distance to the nearest box, inside minus the distance to the
  // complement. Unclamped (may be -inf when no complement piece is near).
  static double sdf(const double x[3], const std::vector<Box>& boxes,
                    const std::vector<Box>& walls) {
    double out = std::numeric_limits<double>::infinity();
    for (const Box& b : boxes) out = std::min(out, sqDist(x, b));
    if (out > 0.0) return std::sqrt(out);
    double in = std::numeric_limits<double>::infinity();
    for (const Box& w : walls) {
      in = std::min(in, sqDist(x, w));
      if (in == 0.0) break;
    }
    return -std::sqrt(in);
  }
};

// Samples: grid index v (integer) sits at index-space x = v + kShift, so no sample lies on a
// cell boundary (a multiple of N). Parts of an opened face that the neighbour's box does not
// cover are void surfaces ON the cell boundary; with samples on those planes the mesher could
// not see them (a concave notch there has a single outside corner sample and dual contouring
// puts its vertex inside the void, up to a sample off the surface).
constexpr double kShift = 0.5;

// True when sample v lies in the interior of the union of the boxes of colour `filter` (all
// when < 0). The sample is strictly inside one cell, so that is its own cell's box.
// Equivalent to sdf(v + kShift) < 0, the classification volumeToMesh uses at isovalue 0.
inline bool insideSample(const VoidContext& ctx, int filter, const int v[3]) {
  const int n = ctx.n;
  Ijk c;
  for (int a = 0; a < 3; ++a) c[a] = floorDiv(v[a], n);
  const int32_t id = ctx.grid->find(c);
  if (id < 0 || !ctx.hollow[id] || (filter >= 0 && ctx.colour[id] != filter)) return false;
  const Box& b = ctx.box[id];
  for (int a = 0; a < 3; ++a) {
    const double x = v[a] + kShift;
    if (!(b.lo[a] < x && x < b.hi[a])) return false;
  }
  return true;
}

// Exact crossing coordinate (index space, along axis a) of the union boundary on the unit edge
// from the interior sample `in` to the exterior sample in + dir * e_a. The edge crosses at most
// one cell boundary (N >= 2); the union continues across it only through an opened face (both
// boxes reach the boundary) whose far box contains the edge's line.
inline double edgeCrossing(const VoidContext& ctx, int filter, const int in[3], int a, int dir) {
  const int n = ctx.n;
  Ijk c;
  for (int k = 0; k < 3; ++k) c[k] = floorDiv(in[k], n);
  const double x0 = in[a] + kShift, x1 = x0 + dir;
  auto clampT = [&](double t) { return dir > 0 ? std::min(std::max(t, x0), x1)
                                               : std::max(std::min(t, x0), x1); };
  const int32_t id = ctx.grid->find(c);
  if (id < 0) return x0;
  const Box& b = ctx.box[id];
  const double exitT = dir > 0 ? b.hi[a] : b.lo[a];
  const double bnd = dir > 0 ? double(n) * (c[a] + 1) : double(n) * c[a];
  const bool reaches = dir > 0 ? exitT >= bnd : exitT <= bnd;
  if (!reaches || (dir > 0 ? x1 <= bnd : x1 >= bnd)) return clampT(exitT);
  Ijk d = c;
  d[a] += dir;
  const int32_t nid = ctx.grid->find(d);
  if (nid < 0 || !ctx.hollow[nid] || (filter >= 0 && ctx.colour[nid] != filter)) return clampT(bnd);
  const Box& nb = ctx.box[nid];
  for (int k = 0; k < 3; ++k) {
    if (k == a) continue;
    const double x = in[k] + kShift;
    if (!(nb.lo[k] < x && x < nb.hi[k])) return clampT(bnd);
  }
  const bool joins = dir > 0 ? nb.lo[a] <= bnd : nb.hi[a] >= bnd;
  if (!joins) return clampT(bnd);
  return clampT(dir > 0 ? nb.hi[a] : nb.lo[a]);
}

// Sharp-feature placement of a mesh vertex (dual contouring with the exact, axis-aligned
// planes): in the largest aligned block of dmax, dmax/2, ..., 2 voxels around x whose corner
// samples differ in sign (a region volumeToMesh may have merged into this vertex), or else in
// the voxel of x if it has sign changes, each coordinate with
// crossings along its axis becomes their mean (the QEF minimiser for axis-aligned normals);
// other coordinates are kept. dmax <= 8 (the leaf size, the largest region OpenVDB merges).
struct SnapInfo {
  int base[3] = {0, 0, 0};  // lowest voxel of the region used
  int d = 0;                // region size in voxels (0: not snapped)
  bool step = false;        // an axis had crossings on more than one plane (a step or fin)
};
Eigen::Vector3d snapVertex(const VoidContext& ctx, int filter, const Eigen::Vector3d& x,
                           int dmax, SnapInfo* info) {
  bool flags[9 * 9 * 9];
  for (int d = dmax; d >= 1; d /= 2) {
    int base[3];
    for (int a = 0; a < 3; ++a) base[a] = floorDiv(int(std::floor(x[a] - kShift)), d) * d;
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
    for (int k = 0; k < m; ++k)
      for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) {
          const int p[3] = {base[0] + i, base[1] + j, base[2] + k};
          flags[(k * m + j) * m + i] = insideSample(ctx, filter, p);
        }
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

// Samples the SDF of the boxes of colour `filter` (all when < 0) into a new level-set grid with
// an identity (index) transform. Parallel over leaf nodes; each leaf written by one task.
openvdb::FloatGrid::Ptr fillGrid(const VoidContext& ctx, int filter) {
  using openvdb::Coord;
  using LeafT = openvdb::FloatTree::LeafNodeType;
  const float bg = float(ctx.band);
  auto grid = openvdb::FloatGrid::create(bg);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);

  // Leaves touched by the band of some box.
  std::vector<std::array<int, 3>> origins;
  for (size_t id = 0; id < ctx.box.size(); ++id) {
    if (!ctx.hollow[id] || (filter >= 0 && ctx.colour[id] != filter)) continue;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = floorDiv(int(std::ceil(ctx.box[id].lo[a] - ctx.band - kShift)), 8);
      hi[a] = floorDiv(int(std::floor(ctx.box[id].hi[a] + ctx.band - kShift)), 8);
    }
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x) origins.push_back({8 * x, 8 * y, 8 * z});
  }
  std::sort(origins.begin(), origins.end());
  origins.erase(std::unique(origins.begin(), origins.end()), origins.end());
  std::vector<LeafT*> leaves(origins.size());
  auto& tree = grid->tree();
  for (size_t i = 0; i < origins.size(); ++i) {
    leaves[i] = tree.touchLeaf(Coord(origins[i][0], origins[i][1], origins[i][2]));
  }

  const int n = ctx.n;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, leaves.size(), 8),
                    [&](const tbb::blocked_range<size_t>& r) {
    std::vector<Box> boxes, walls;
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
            double x[3];
            for (int vx = vlo[0]; vx <= vhi[0]; ++vx) {
              x[0] = vx + kShift;
              for (int vy = vlo[1]; vy <= vhi[1]; ++vy) {
                x[1] = vy + kShift;
                for (int vz = vlo[2]; vz <= vhi[2]; ++vz) {
                  x[2] = vz + kShift;
                  if (own) {
                    const Box& b = ctx.box[cid];
                    double depth = std::numeric_limits<double>::infinity();
                    for (int a = 0; a < 3; ++a) {
                      depth = std::min(depth, std::min(x[a] - b.lo[a], b.hi[a] - x[a]));
                    }
                    if (depth >= ctx.band) {
                      leaf->setValueOff(LeafT::coordToOffset(Coord(vx, vy, vz)), -bg);
                      continue;
                    }
                  }
                  const double d = VoidContext::sdf(x, boxes, walls);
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
  });
  openvdb::tools::pruneLevelSet(tree);
  return grid;
}

// One colour's mesh in index space plus the checks.
struct ColourMesh {
  std::vector<Eigen::Vector3d> xs;  // index-space points
  std::vector<std::array<int32_t, 3>> tris;
};

// Runs volumeToMesh, triangulates, drops triangles with a repeated index, merges exactly equal
// points, drops unused points. Level-set polygons face into the negative region, i.e. into the
// void. Output order follows the mesher's (deterministic) order; points numbered by first use.
ColourMesh extract(const openvdb::FloatGrid& grid, double adaptivity,
                   const openvdb::BoolTree::ConstPtr& noMerge) {
  openvdb::tools::VolumeToMesh mesher(0.0, adaptivity, true);
  if (noMerge) mesher.setAdaptivityMask(noMerge);
  mesher(grid);
  std::vector<openvdb::Vec3s> pts(mesher.pointListSize());
  for (size_t i = 0; i < pts.size(); ++i) pts[i] = mesher.pointList()[i];
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  for (size_t pi = 0; pi < mesher.polygonPoolListSize(); ++pi) {
    const openvdb::tools::PolygonPool& pool = mesher.polygonPoolList()[pi];
    for (size_t i = 0; i < pool.numQuads(); ++i) quads.push_back(pool.quad(i));
    for (size_t i = 0; i < pool.numTriangles(); ++i) tris.push_back(pool.triangle(i));
  }

  // Exact-duplicate points -> representative (lowest index with that position).
  std::vector<uint32_t> order(pts.size());
  std::iota(order.begin(), order.end(), 0u);
  auto less = [&](uint32_t a, uint32_t b) {
    const auto &p = pts[a], &q = pts[b];
    if (p[0] != q[0]) return p[0] < q[0];
    if (p[1] != q[1]) return p[1] < q[1];
    if (p[2] != q[2]) return p[2] < q[2];
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<uint32_t> rep(pts.size());
  for (size_t i = 0; i < order.size(); ++i) {
    if (i > 0 && pts[order[i]] == pts[order[i - 1]]) {
      rep[order[i]] = rep[order[i - 1]];
    } else {
      rep[order[i]] = order[i];
    }
  }

  ColourMesh m;
  std::vector<int32_t> newIndex(pts.size(), -1);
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
        m.xs.emplace_back(pts[v[k]][0] + kShift, pts[v[k]][1] + kShift, pts[v[k]][2] + kShift);
      }
      t[k] = ni;
    }
    m.tris.push_back(t);
  };
  m.tris.reserve(2 * quads.size() + tris.size());
  for (const auto& q : quads) {
    emit(q[0], q[1], q[2]);
    emit(q[0], q[2], q[3]);
  }
  for (const auto& t : tris) emit(t[0], t[1], t[2]);
  return m;
}

// Points closer than this (index units, samples) are one point. Far below the 0.5-sample
// accuracy of the mesh, but above float32 resolution of world coordinates: 1e-3 of a 0.125 mm
// sample (2 mm cell, N = 16) is 1.25e-4 mm, the float32 spacing at 1000 mm.
constexpr double kWeldSamples = 1e-3;

// Pinch separation: distance (index units) by which each point of a non-manifold edge created
// by welding is moved back toward its unsnapped position. Far above float32 resolution (0.02 of
// a 0.125 mm sample is 2.5e-3 mm), far below the 0.5-sample accuracy.
constexpr double kPinchSamples = 0.02;

// Points within `tol` of an earlier representative join it (deterministic: index order,
// earliest representative). Returns the representative of every point.
std::vector<int32_t> weldIndex(const std::vector<Eigen::Vector3d>& xs, double tol) {
  struct Key {
    int64_t i, j, k;
    bool operator==(const Key& o) const { return i == o.i && j == o.j && k == o.k; }
  };
  struct Hash {
    size_t operator()(const Key& q) const {
      return size_t(q.i * 73856093) ^ size_t(q.j * 19349663) ^ size_t(q.k * 83492791);
    }
  };
  std::unordered_map<Key, std::vector<int32_t>, Hash> cells;
  cells.reserve(xs.size());
  std::vector<int32_t> rep(xs.size());
  const double inv = 1.0 / tol, tol2 = tol * tol;
  for (size_t i = 0; i < xs.size(); ++i) {
    const Key c{int64_t(std::floor(xs[i].x() * inv)), int64_t(std::floor(xs[i].y() * inv)),
                int64_t(std::floor(xs[i].z() * inv))};
    int32_t best = -1;
    for (int64_t dz = -1; dz <= 1; ++dz)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = cells.find({c.i + dx, c.j + dy, c.k + dz});
          if (it == cells.end()) continue;
          for (int32_t r : it->second) {
            if ((xs[r] - xs[i]).squaredNorm() <= tol2 && (best < 0 || r < best)) best = r;
          }
        }
    if (best < 0) {
      best = int32_t(i);
      cells[c].push_back(best);
    }
    rep[i] = best;
  }
  return rep;
}

using Tris = std::vector<std::array<int32_t, 3>>;

// Triangles with a repeated point dropped, then coincident pairs of opposite orientation
// (zero-volume fins left by welding).
Tris dropDegenerateAndCancelling(const Tris& in) {
  Tris tris;
  for (const auto& t : in) {
    if (t[0] != t[1] && t[1] != t[2] && t[2] != t[0]) tris.push_back(t);
  }
  const size_t nt = tris.size();
  std::vector<std::array<int32_t, 4>> keys(nt);  // a, min(b,c), max(b,c), triangle id
  std::vector<int8_t> sign(nt);
  for (size_t i = 0; i < nt; ++i) {
    auto t = tris[i];
    while (t[0] > t[1] || t[0] > t[2]) std::rotate(t.begin(), t.begin() + 1, t.end());
    sign[i] = t[1] < t[2] ? 1 : -1;
    keys[i] = {t[0], std::min(t[1], t[2]), std::max(t[1], t[2]), int32_t(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<uint8_t> drop(nt, 0);
  for (size_t i = 0; i < nt;) {
    size_t j = i;
    while (j < nt && keys[j][0] == keys[i][0] && keys[j][1] == keys[i][1] &&
           keys[j][2] == keys[i][2]) {
      ++j;
    }
    std::vector<int32_t> pos, neg;
    for (size_t k = i; k < j; ++k) (sign[keys[k][3]] > 0 ? pos : neg).push_back(keys[k][3]);
    for (size_t k = 0; k < std::min(pos.size(), neg.size()); ++k) drop[pos[k]] = drop[neg[k]] = 1;
    i = j;
  }
  Tris out;
  for (size_t i = 0; i < nt; ++i) {
    if (!drop[i]) out.push_back(tris[i]);
  }
  return out;
}

inline uint64_t edgeKey(int32_t a, int32_t b) { return (uint64_t(uint32_t(a)) << 32) | uint32_t(b); }

// Endpoints of edges used by more than two triangles.
std::vector<uint8_t> nonManifoldPoints(const Tris& tris, size_t np) {
  std::unordered_map<uint64_t, int> count;
  count.reserve(3 * tris.size());
  for (const auto& t : tris)
    for (int e = 0; e < 3; ++e) {
      const int32_t a = t[e], b = t[(e + 1) % 3];
      ++count[edgeKey(std::min(a, b), std::max(a, b))];
    }
  std::vector<uint8_t> bad(np, 0);
  for (const auto& [k, c] : count) {
    if (c <= 2) continue;
    bad[k >> 32] = 1;
    bad[k & 0xffffffffu] = 1;
  }
  // Pinch points: a vertex whose triangles form more than one fan (two sheets of the cavity
  // touching at a point, e.g. at the end of a pinched box edge).
  std::vector<std::vector<int32_t>> inc(np);
  for (size_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) inc[tris[f][k]].push_back(int32_t(f));
  std::unordered_map<int32_t, int32_t> next;
  for (size_t u = 0; u < np; ++u) {
    if (bad[u] || inc[u].size() < 3) continue;
    next.clear();
    bool ok = true;
    for (int32_t f : inc[u]) {
      int k = 0;
      while (tris[f][k] != int32_t(u)) ++k;
      if (!next.emplace(tris[f][(k + 1) % 3], tris[f][(k + 2) % 3]).second) ok = false;
    }
    if (ok) {
      int32_t v = next.begin()->first;
      size_t steps = 0;
      do {
        const auto it = next.find(v);
        if (it == next.end()) break;
        v = it->second;
        ++steps;
      } while (v != next.begin()->first && steps <= next.size());
      ok = steps == next.size() && v == next.begin()->first;
    }
    if (!ok) bad[u] = 1;
  }
  return bad;
}

// Same criterion as topology.cc (relative to the longest edge), slightly stricter margin.
bool collinear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, bc = c - b;
  const double l2 = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  return ab.cross(ac).norm() <= 1e-9 * l2;
}

// Zero-area triangles (a, b, c) with c strictly inside edge ab are removed by splitting the
// neighbour (b, a, d) across ab at c into (b, c, d) and (c, a, d): the surface and its
// orientation are unchanged, the cap disappears. Skipped when the new edge cd exists already.
void repairCaps(const std::vector<Eigen::Vector3d>& xs, Tris* tris) {
  for (int pass = 0; pass < 4; ++pass) {
    std::unordered_map<uint64_t, int32_t> owner;  // directed edge -> triangle
    owner.reserve(3 * tris->size());
    for (size_t f = 0; f < tris->size(); ++f)
      for (int e = 0; e < 3; ++e) owner[edgeKey((*tris)[f][e], (*tris)[f][(e + 1) % 3])] = int32_t(f);
    std::vector<uint8_t> dead(tris->size(), 0), touched(tris->size(), 0);
    Tris added;
    bool changed = false;
    for (size_t f = 0; f < tris->size(); ++f) {
      if (touched[f]) continue;
      const auto t = (*tris)[f];
      if (!collinear(xs[t[0]], xs[t[1]], xs[t[2]])) continue;
      // The longest edge (a, b); c is between a and b.
      int best = 0;
      double l = -1.0;
      for (int e = 0; e < 3; ++e) {
        const double d = (xs[t[(e + 1) % 3]] - xs[t[e]]).squaredNorm();
        if (d > l) {
          l = d;
          best = e;
        }
      }
      const int32_t a = t[best], b = t[(best + 1) % 3], c = t[(best + 2) % 3];
      const auto it = owner.find(edgeKey(b, a));
      if (it == owner.end() || touched[it->second]) continue;
      const int32_t g = it->second;
      const auto& u = (*tris)[g];
      int32_t d = -1;
      for (int k = 0; k < 3; ++k) {
        if (u[k] != a && u[k] != b) d = u[k];
      }
      if (d < 0 || d == c || owner.count(edgeKey(c, d)) || owner.count(edgeKey(d, c))) continue;
      if (collinear(xs[b], xs[c], xs[d]) || collinear(xs[c], xs[a], xs[d])) continue;
      dead[f] = dead[g] = 1;
      touched[f] = touched[g] = 1;
      added.push_back({b, c, d});
      added.push_back({c, a, d});
      changed = true;
    }
    if (!changed) return;
    Tris next;
    for (size_t f = 0; f < tris->size(); ++f) {
      if (!dead[f]) next.push_back((*tris)[f]);
    }
    next.insert(next.end(), added.begin(), added.end());
    *tris = std::move(next);
  }
}

// Planar simplification (index space, exact: the surface as a point set does not change).
// The snapped mesh of a union of boxes is made of axis-aligned planar pieces, each
// triangulated at sample resolution by volumeToMesh. A vertex u is removed by the half-edge
// collapse u -> w when every triangle around u lies in an axis-aligned plane that also
// contains w: inside a flat region any neighbour qualifies, on a crease between two planes
// only the neighbours along the crease (which are collinear with u), and corners (three planes)
// and points off the box planes (e.g. pinch separations) stay. A collapse is taken only when
// u's triangles form one closed fan, each plane around u is faced from one side, the link
// condition holds (u and w share exactly the two neighbours opposite edge uw, each of valence
// > 3), and every moved triangle keeps its orientation in its plane with a sine of its
// smallest angle above kMinSine (so float32 rounding cannot make it degenerate). Such a fan
// from a boundary vertex tiles the same polygon, so no point of the surface moves and no
// intersection can appear. Among valid targets the one with the best worst angle is taken.
// Deterministic: vertices in index order, passes until nothing changes.
constexpr double kPlaneTol = 1e-7;  // index units: "same plane" for snapped coordinates
constexpr double kMinSine = 1e-3;

// The axis whose coordinate the three points share, or -1.
inline int planeAxis(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  for (int ax = 0; ax < 3; ++ax) {
    if (std::abs(a[ax] - b[ax]) <= kPlaneTol && std::abs(a[ax] - c[ax]) <= kPlaneTol) return ax;
  }
  return -1;
}

// Twice the signed area of (a, b, c) projected along `axis` (right-handed (axis+1, axis+2)).
inline double area2(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    int axis) {
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;
  return (b[i] - a[i]) * (c[j] - a[j]) - (b[j] - a[j]) * (c[i] - a[i]);
}

// Sine of the smallest angle of (a, b, c) from its doubled area: min over corners of
// 2A / (|e1| |e2|).
inline double minSine(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                      double twiceArea) {
  const double ab = (b - a).norm(), bc = (c - b).norm(), ca = (a - c).norm();
  const double m = std::max({ab * ca, ab * bc, bc * ca});
  return m > 0.0 ? std::abs(twiceArea) / m : 0.0;
}

// Returns the number of collapses.
size_t simplifyPlanar(const std::vector<Eigen::Vector3d>& xs, Tris* tris) {
  const size_t np = xs.size();
  Tris& t = *tris;
  std::vector<uint8_t> alive(t.size(), 1);
  std::vector<std::vector<int32_t>> inc(np);
  for (size_t f = 0; f < t.size(); ++f)
    for (int k = 0; k < 3; ++k) inc[t[f][k]].push_back(int32_t(f));
  std::vector<int8_t> axisOf(t.size()), signOf(t.size());
  for (size_t f = 0; f < t.size(); ++f) {
    const int ax = planeAxis(xs[t[f][0]], xs[t[f][1]], xs[t[f][2]]);
    axisOf[f] = int8_t(ax);
    signOf[f] = ax < 0 ? 0 : (area2(xs[t[f][0]], xs[t[f][1]], xs[t[f][2]], ax) > 0 ? 1 : -1);
  }
  // Scratch.
  std::vector<int32_t> next(np, -1), mark(np, -1);
  int32_t stamp = 0;
  auto neighbours = [&](int32_t v, std::vector<int32_t>* out) {
    out->clear();
    for (int32_t f : inc[v])
      for (int k = 0; k < 3; ++k)
        if (t[f][k] != v) out->push_back(t[f][k]);
    std::sort(out->begin(), out->end());
    out->erase(std::unique(out->begin(), out->end()), out->end());
  };
  size_t collapses = 0;
  std::vector<int32_t> nu, nw, ring;
  for (int pass = 0; pass < 16; ++pass) {
    size_t before = collapses;
    for (int32_t u = 0; u < int32_t(np); ++u) {
      const auto& fu = inc[u];
      if (fu.size() < 3) continue;
      // Planes around u: every triangle planar, at most one sign per (axis, offset); the
      // offset is u's own coordinate, so the axis identifies the plane.
      int8_t sgn[3] = {0, 0, 0};
      bool ok = true;
      for (int32_t f : fu) {
        const int ax = axisOf[f];
        if (ax < 0 || (sgn[ax] != 0 && sgn[ax] != signOf[f])) {
          ok = false;
          break;
        }
        sgn[ax] = signOf[f];
      }
      if (!ok || (sgn[0] != 0) + (sgn[1] != 0) + (sgn[2] != 0) > 2) continue;
      // One closed fan: (u, a, b) maps a -> b; a single cycle through all triangles.
      ring.clear();
      for (int32_t f : fu) {
        int k = 0;
        while (t[f][k] != u) ++k;
        const int32_t a = t[f][(k + 1) % 3], b = t[f][(k + 2) % 3];
        if (next[a] >= 0) ok = false;
        next[a] = b;
        ring.push_back(a);
      }
      if (ok) {
        int32_t v = ring[0];
        size_t steps = 0;
        do {
          v = next[v];
          ++steps;
        } while (v >= 0 && v != ring[0] && steps <= ring.size());
        ok = v == ring[0] && steps == ring.size();
      }
      std::vector<int32_t> cycle;
      if (ok) {  // ring in fan order
        int32_t v = ring[0];
        for (size_t s = 0; s < ring.size(); ++s) {
          cycle.push_back(v);
          v = next[v];
        }
      }
      for (int32_t a : ring) next[a] = -1;
      if (!ok) continue;
      neighbours(u, &nu);
      ++stamp;
      for (int32_t v : nu) mark[v] = stamp;
      int32_t bestW = -1;
      double bestQ = kMinSine;
      const size_t m = cycle.size();
      for (size_t ci = 0; ci < m; ++ci) {
        const int32_t w = cycle[ci];
        // w must lie in every plane around u.
        bool inPlanes = true;
        for (int ax = 0; ax < 3; ++ax)
          if (sgn[ax] != 0 && std::abs(xs[w][ax] - xs[u][ax]) > kPlaneTol) inPlanes = false;
        if (!inPlanes) continue;
        // Link condition: common neighbours are exactly the fan neighbours of w in the ring.
        const int32_t l = cycle[(ci + m - 1) % m], r = cycle[(ci + 1) % m];
        if (l == r) continue;
        neighbours(w, &nw);
        int common = 0;
        bool linkOk = true;
        for (int32_t v : nw) {
          if (mark[v] != stamp) continue;
          ++common;
          if (v != l && v != r) linkOk = false;
        }
        if (!linkOk || common != 2) continue;
        if (inc[l].size() <= 3 || inc[r].size() <= 3) continue;
        // Moved triangles keep orientation and shape.
        double q = std::numeric_limits<double>::infinity();
        for (int32_t f : fu) {
          std::array<int32_t, 3> nt = t[f];
          bool hasW = false;
          for (int k = 0; k < 3; ++k) {
            if (nt[k] == w) hasW = true;
            if (nt[k] == u) nt[k] = w;
          }
          if (hasW) continue;
          const int ax = axisOf[f];
          const double a2 = area2(xs[nt[0]], xs[nt[1]], xs[nt[2]], ax);
          if ((a2 > 0 ? 1 : -1) != signOf[f] || a2 == 0.0) {
            q = 0.0;
            break;
          }
          q = std::min(q, minSine(xs[nt[0]], xs[nt[1]], xs[nt[2]], a2));
          if (q <= bestQ) break;
        }
        if (q > bestQ) {
          bestQ = q;
          bestW = w;
        }
      }
      if (bestW < 0) continue;
      // Collapse u -> bestW.
      const int32_t w = bestW;
      std::vector<int32_t> moved;
      for (int32_t f : fu) {
        bool hasW = false;
        for (int k = 0; k < 3; ++k) hasW = hasW || t[f][k] == w;
        if (hasW) {
          alive[f] = 0;
          for (int k = 0; k < 3; ++k) {
            const int32_t v = t[f][k];
            if (v == u) continue;
            auto& iv = inc[v];
            iv.erase(std::find(iv.begin(), iv.end(), f));
          }
        } else {
          for (int k = 0; k < 3; ++k)
            if (t[f][k] == u) t[f][k] = w;
          moved.push_back(f);
        }
      }
      inc[u].clear();
      for (int32_t f : moved) inc[w].push_back(f);
      ++collapses;
    }
    if (collapses == before) break;
  }
  Tris out;
  out.reserve(t.size());
  for (size_t f = 0; f < t.size(); ++f)
    if (alive[f]) out.push_back(t[f]);
  t = std::move(out);
  return collapses;
}

// The output form of one colour's mesh. Points within kWeldSamples are welded (index space);
// where that welding joins the two sides of a pinch (a non-manifold edge: two parts of the void
// touching along a box edge, which volumeToMesh kept apart by a sample and snapping put on the
// same line) the points of that edge are moved kPinchSamples back toward their unsnapped
// positions and welded again. Triangles with a repeated point and cancelling pairs are dropped,
// collinear caps repaired, the points mapped to world mm, every coordinate rounded to float32
// (what binary STL and slicers keep) and equal positions welded again. Whatever the topology
// check then says about the result holds for its float32 form too.
TriMesh cleanMesh(const ColourMesh& cm, const std::vector<Eigen::Vector3d>& unsnapped,
                  const LatticeGeometry& geom, int n, bool simplify, double* moved_samples) {
  *moved_samples = 0.0;
  std::vector<Eigen::Vector3d> xs = cm.xs;
  std::vector<int32_t> rep;
  Tris tris;
  for (int iter = 0; iter < 4; ++iter) {
    rep = weldIndex(xs, kWeldSamples);
    tris.clear();
    for (const auto& t : cm.tris) tris.push_back({rep[t[0]], rep[t[1]], rep[t[2]]});
    tris = dropDegenerateAndCancelling(tris);
    if (iter == 3) break;
    const std::vector<uint8_t> bad = nonManifoldPoints(tris, xs.size());
    bool moved = false;
    for (size_t i = 0; i < xs.size(); ++i) {
      if (!bad[rep[i]]) continue;
      const Eigen::Vector3d d = unsnapped[i] - xs[i];
      const double len = d.norm();
      if (len <= kWeldSamples) continue;
      const double step = std::min(kPinchSamples, 0.5 * len);
      xs[i] += step * d / len;
      *moved_samples += step;  // bound on the distance moved (summed over iterations)
      moved = true;
    }
    if (!moved) break;
  }
  repairCaps(xs, &tris);
  if (simplify) simplifyPlanar(xs, &tris);
  TriMesh w;
  w.vertices.resize(xs.size());
  for (size_t i = 0; i < xs.size(); ++i) {
    Eigen::Vector3d p = geom.toWorld(xs[i] / n);
    for (int a = 0; a < 3; ++a) p[a] = double(float(p[a]));
    w.vertices[i] = p;
  }
  w.triangles = std::move(tris);
  w = weldVertices(w, 0.0);
  w.triangles = dropDegenerateAndCancelling(w.triangles);
  if (geom.det() < 0.0) {
    for (auto& t : w.triangles) std::swap(t[1], t[2]);
  }
  TriMesh out;
  std::vector<int32_t> remap(w.vertices.size(), -1);
  for (const auto& tri : w.triangles) {
    std::array<int32_t, 3> t;
    for (int k = 0; k < 3; ++k) {
      int32_t& r = remap[tri[k]];
      if (r < 0) {
        r = int32_t(out.vertices.size());
        out.vertices.push_back(w.vertices[tri[k]]);
      }
      t[k] = r;
    }
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace

bool VoidMeshOptions::IsValid(std::string* error) const {
  std::ostringstream e;
  if (samples_per_cell < 2 || samples_per_cell > 32) {
    e << "samples_per_cell must be in [2, 32], got " << samples_per_cell;
  } else if (!(band_samples >= 2.0 && band_samples <= 8.0)) {
    e << "band_samples must be in [2, 8], got " << band_samples;
  } else if (!(adaptivity >= 0.0 && adaptivity <= 1.0)) {
    e << "adaptivity must be in [0, 1], got " << adaptivity;
  } else if (!(max_deviation_samples > 0.0 && max_deviation_samples <= 2.0)) {
    e << "max_deviation_samples must be in (0, 2], got " << max_deviation_samples;
  }
  if (e.tellp() > 0) {
    if (error) *error = e.str();
    return false;
  }
  return true;
}

openvdb::math::Transform::Ptr shearedTransform(const LatticeGeometry& geom,
                                               int samples_per_cell) {
  // OpenVDB uses row vectors: world = [index, 1] * M, so M's 3x3 block is (A / N)^T and the
  // translation row is the world point of grid index 0, lattice u = kShift / N (1, 1, 1).
  openvdb::math::Mat4d m = openvdb::math::Mat4d::identity();
  const Eigen::Vector3d o0 = geom.toWorld(Eigen::Vector3d::Constant(kShift / samples_per_cell));
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = geom.A(c, r) / samples_per_cell;
    m(3, r) = o0(r);
  }
  return openvdb::math::Transform::createLinearTransform(m);
}

VoidMeshResult meshVoids(const Structure& s, const VoidMeshOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) throwError(ErrorCode::kBadOptions, "voids: " + err);
  if (!s.grid) throwError(ErrorCode::kBadInput, "voids: structure has no cell grid");
  const CellGrid& grid = *s.grid;
  if (s.off.size() != grid.size()) {
    throwError(ErrorCode::kBadInput, "voids: structure has " + std::to_string(s.off.size()) +
                                         " offsets for " + std::to_string(grid.size()) +
                                         " cells");
  }
  for (size_t id = 0; id < s.off.size(); ++id) {
    for (double o : s.off[id]) {
      if (!(o >= 0.0 && o <= 1.0)) {
        throwError(ErrorCode::kBadInput,
                   "voids: cell " + std::to_string(id) + " has a face offset outside [0, 1]");
      }
    }
  }
  openvdb::initialize();

  VoidMeshResult res;
  const Clock::time_point t0 = Clock::now();
  const int n = options.samples_per_cell;
  VoidContext ctx;
  ctx.grid = &grid;
  ctx.n = n;
  ctx.band = options.band_samples;
  ctx.ring = int(std::ceil(options.band_samples / n));
  const size_t nc = grid.size();
  ctx.hollow.assign(nc, 0);
  ctx.box.resize(nc);
  ctx.colour.assign(nc, -1);
  const LatticeGeometry& geom = grid.geom;
  const double detA = std::abs(geom.det());
  Eigen::Vector3d ref = Eigen::Vector3d::Zero();
  if (nc > 0) ref = geom.toWorld((grid.box_lo.cast<double>() + 0.5 * grid.box_dims.cast<double>()));
  Moments q;  // moments of p - ref
  for (size_t id = 0; id < nc; ++id) {
    if (!s.hasVoid(id)) continue;
    ctx.hollow[id] = 1;
    ++res.carved_cells;
    const auto& o = s.off[id];
    const Ijk& c = grid.cells[id];
    Eigen::Vector3d w, mid;
    for (int a = 0; a < 3; ++a) {
      const double lo = c[a] + o[2 * a], hi = c[a] + 1.0 - o[2 * a + 1];
      ctx.box[id].lo[a] = n * lo;
      ctx.box[id].hi[a] = n * hi;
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
  res.predicted.v = q.v;
  res.predicted.p = q.p + q.v * ref;
  res.predicted.pp =
      q.pp + q.p * ref.transpose() + ref * q.p.transpose() + q.v * ref * ref.transpose();

  // Cavities: union through open faces whose cross-sections overlap with positive area.
  UnionFind uf(nc);
  for (size_t id = 0; id < nc; ++id) {
    if (!ctx.hollow[id]) continue;
    for (int a = 0; a < 3; ++a) {
      Ijk m = grid.cells[id];
      m[a] += 1;
      const int32_t nb = grid.find(m);
      if (nb < 0 || !ctx.hollow[nb]) continue;
      if (s.off[id][2 * a + 1] != 0.0 || s.off[nb][2 * a] != 0.0) continue;
      bool overlap = true;
      for (int b = 0; b < 3; ++b) {
        if (b == a) continue;
        const double lo = std::max(ctx.box[id].lo[b], ctx.box[nb].lo[b]);
        const double hi = std::min(ctx.box[id].hi[b], ctx.box[nb].hi[b]);
        if (!(hi > lo)) overlap = false;
      }
      if (overlap) uf.unite(int32_t(id), nb);
    }
  }
  std::vector<int32_t> cavity(nc, -1);
  std::vector<int32_t> rootCavity(nc, -1);
  std::vector<std::vector<int32_t>> cavityCells;
  for (size_t id = 0; id < nc; ++id) {
    if (!ctx.hollow[id]) continue;
    const int32_t r = uf.find(int32_t(id));
    if (rootCavity[r] < 0) {
      rootCavity[r] = int32_t(cavityCells.size());
      cavityCells.emplace_back();
    }
    cavity[id] = rootCavity[r];
    cavityCells[cavity[id]].push_back(int32_t(id));
  }
  res.cavities = cavityCells.size();

  // Greedy colouring in cavity order (= order of lowest cell id).
  std::vector<int32_t> cavColour(cavityCells.size(), -1);
  std::vector<uint8_t> used;
  int ncol = 0;
  for (size_t cv = 0; cv < cavityCells.size(); ++cv) {
    used.assign(size_t(ncol) + 1, 0);
    for (int32_t id : cavityCells[cv]) {
      const Ijk& c = grid.cells[id];
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int32_t nb = grid.find(c + Ijk(dx, dy, dz));
            if (nb < 0 || cavity[nb] < 0 || cavity[nb] == int32_t(cv)) continue;
            const int32_t col = cavColour[cavity[nb]];
            if (col >= 0) used[col] = 1;
          }
    }
    int col = 0;
    while (used[col]) ++col;
    cavColour[cv] = col;
    ncol = std::max(ncol, col + 1);
  }
  res.colours = size_t(ncol);
  for (size_t id = 0; id < nc; ++id) {
    if (ctx.hollow[id]) ctx.colour[id] = cavColour[cavity[id]];
  }

  if (options.build_grid) {
    res.grid = fillGrid(ctx, -1);
    res.grid->setName("voids");
    res.grid->setTransform(shearedTransform(geom, n));
    res.grid->insertMeta("sfcarve_sdf_units", openvdb::StringMetadata("index samples"));
    res.grid->insertMeta("sfcarve_samples_per_cell", openvdb::Int32Metadata(n));
  }
  res.fill_seconds = secondsSince(t0);
  if (!options.build_mesh) return res;

  // Colours are independent: meshed in parallel (each also uses TBB inside), merged in colour
  // order, so the result does not depend on the thread count.
  struct ColourOut {
    TriMesh world;
    size_t degenerate = 0, shells = 0;
    bool closed = false, fallback = false;
    double dev = 0.0, fill_seconds = 0.0, mesh_seconds = 0.0;
  };
  std::vector<ColourOut> outs(size_t(std::max(ncol, 0)));
  tbb::parallel_for(tbb::blocked_range<int>(0, ncol, 1), [&](const tbb::blocked_range<int>& cr) {
  for (int col = cr.begin(); col != cr.end(); ++col) {
    ColourOut& out = outs[size_t(col)];
    const Clock::time_point tf = Clock::now();
    const openvdb::FloatGrid::Ptr cg = fillGrid(ctx, col);
    out.fill_seconds = secondsSince(tf);
    const Clock::time_point tm = Clock::now();

    // Fallback ladder of (adaptivity, snap block, refine): the requested adaptivity with
    // snapping in blocks of up to 4 voxels; the same with a no-merge mask on regions whose
    // crossings lie on two parallel planes (steps, fins; up to 3 re-meshing rounds); the same
    // without snapping; adaptivity 0 with per-voxel snapping; plain adaptivity 0.
    struct Try {
      double adaptivity;
      int snap;
      bool refine;  // re-mesh with a no-merge mask where a region spans two planes
    };
    std::vector<Try> ladder;
    const int firstSnap = options.snap ? (options.adaptivity > 0.0 ? 8 : 1) : 0;
    ladder.push_back({options.adaptivity, firstSnap, false});
    if (firstSnap > 1) ladder.push_back({options.adaptivity, firstSnap, true});
    if (options.snap) ladder.push_back({options.adaptivity, 0, false});
    if (options.adaptivity > 0.0) {
      if (options.snap) ladder.push_back({0.0, 1, false});
      ladder.push_back({0.0, 0, false});
    }
    // Accept the first try that is closed, oriented, inward, non-degenerate and within the
    // deviation limit (all checked on the float32 form, see cleanMesh); see below otherwise.
    struct Candidate {
      TriMesh world;
      MeshTopology topo;
      double dev = 0.0;
      bool topoOk = false;
    };
    std::vector<Candidate> tried;
    size_t chosen = SIZE_MAX;
    for (size_t step = 0; step < ladder.size() && chosen == SIZE_MAX; ++step) {
      const int snapBlock = ladder[step].snap;
      // With snapping, regions whose vertex would have to sit on two parallel planes (a step
      // or a fin inside a merged region) are marked in a no-merge mask and the colour is
      // re-meshed; marked voxels then get a vertex each, snapped in their own voxel.
      openvdb::BoolTree::Ptr noMerge;
      ColourMesh cm;
      std::vector<Eigen::Vector3d> unsnapped;
      std::vector<double> dev;
      const int rounds = ladder[step].refine ? 4 : 1;
      for (int round = 0; round < rounds; ++round) {
        cm = extract(*cg, ladder[step].adaptivity, noMerge);
        unsnapped = cm.xs;
        dev.assign(cm.xs.size(), 0.0);
        std::vector<SnapInfo> info(cm.xs.size());
        tbb::parallel_for(tbb::blocked_range<size_t>(0, cm.xs.size(), 1024),
                          [&](const tbb::blocked_range<size_t>& r) {
          std::vector<Box> boxes, walls;
          for (size_t i = r.begin(); i != r.end(); ++i) {
            if (snapBlock > 0) {
              int block = snapBlock;
              if (noMerge) {
                const openvdb::Coord v(int(std::floor(cm.xs[i].x() - kShift)),
                                       int(std::floor(cm.xs[i].y() - kShift)),
                                       int(std::floor(cm.xs[i].z() - kShift)));
                if (noMerge->isValueOn(v)) block = 1;
              }
              cm.xs[i] = snapVertex(ctx, col, cm.xs[i], block, &info[i]);
            }
            const double x[3] = {cm.xs[i].x(), cm.xs[i].y(), cm.xs[i].z()};
            const Ijk c(floorDiv(int(std::floor(x[0])), n), floorDiv(int(std::floor(x[1])), n),
                        floorDiv(int(std::floor(x[2])), n));
            if (!ctx.gather(c, col, &boxes, &walls)) {
              dev[i] = std::numeric_limits<double>::infinity();
              continue;
            }
            dev[i] = std::abs(VoidContext::sdf(x, boxes, walls));
          }
        });
        if (round + 1 == rounds) break;
        bool marked = false;
        if (!noMerge) noMerge = openvdb::BoolTree::Ptr(new openvdb::BoolTree(false));
        for (size_t i = 0; i < info.size(); ++i) {
          const SnapInfo& si = info[i];
          if (si.d <= 1 || !(si.step || dev[i] > options.max_deviation_samples)) continue;
          for (int z = 0; z < si.d; ++z)
            for (int y = 0; y < si.d; ++y)
              for (int x = 0; x < si.d; ++x) {
                const openvdb::Coord v(si.base[0] + x, si.base[1] + y, si.base[2] + z);
                if (!noMerge->isValueOn(v)) {
                  noMerge->setValueOn(v, true);
                  marked = true;
                }
              }
        }
        if (!marked) break;
      }
      Candidate cand;
      for (double d : dev) cand.dev = std::max(cand.dev, d);
      double pinchMove = 0.0;
      cand.world = cleanMesh(cm, unsnapped, geom, n, options.simplify, &pinchMove);
      cand.dev += std::min(pinchMove, 3 * kPinchSamples);  // points moved apart at pinches
      cand.topo = analyzeTopology(cand.world);
      cand.topoOk = cand.topo.closed() && cand.topo.oriented();
      for (const auto& sh : cand.topo.shells) cand.topoOk = cand.topoOk && sh.is_void;
      if (cand.topoOk && cand.topo.degenerate_triangles == 0 &&
          cand.dev <= options.max_deviation_samples) {
        chosen = tried.size();
      }
      tried.push_back(std::move(cand));
    }
    // None passed: the first closed, oriented one within the deviation limit (zero-area
    // triangles with distinct float32 points allowed); else (features thinner than a sample,
    // e.g. tau_min N < 1, that no vertex placement resolves) the closed, oriented,
    // non-degenerate try with the smallest deviation (ties: the earlier, coarser try); else the
    // closed, oriented one with the smallest deviation; else the last.
    for (size_t i = 0; i < tried.size() && chosen == SIZE_MAX; ++i) {
      if (tried[i].topoOk && tried[i].dev <= options.max_deviation_samples) chosen = i;
    }
    for (int pass = 0; pass < 2 && chosen == SIZE_MAX; ++pass) {
      for (size_t i = 0; i < tried.size(); ++i) {
        if (!tried[i].topoOk || (pass == 0 && tried[i].topo.degenerate_triangles > 0)) continue;
        if (chosen == SIZE_MAX || tried[i].dev < tried[chosen].dev) chosen = i;
      }
    }
    if (chosen == SIZE_MAX) chosen = tried.size() - 1;
    Candidate& best = tried[chosen];
    out.fallback = chosen > 0;
    out.closed = best.topoOk;
    out.degenerate = best.topo.degenerate_triangles;
    out.dev = best.dev;
    out.shells = best.topo.shells.size();
    out.world = std::move(best.world);
    out.mesh_seconds = secondsSince(tm);
  }
  });
  bool allClosed = true;
  for (const ColourOut& out : outs) {  // fill / mesh seconds: summed over colours (CPU-like)
    res.fill_seconds += out.fill_seconds;
    res.mesh_seconds += out.mesh_seconds;
    res.fallbacks += out.fallback ? 1 : 0;
    allClosed = allClosed && out.closed;
    res.degenerate_triangles += out.degenerate;
    res.max_deviation_samples = std::max(res.max_deviation_samples, out.dev);
    res.shells += out.shells;
    res.mesh.append(out.world);
  }
  res.triangles = res.mesh.triangles.size();
  res.closed = allClosed;
  return res;
}

}  // namespace sfcarve
