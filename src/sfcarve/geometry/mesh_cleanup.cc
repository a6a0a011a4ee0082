// Mesh clean-up: weld (hash grid), cancelling faces, pinch points, caps, planar collapses.
#include "sfcarve/geometry/mesh_cleanup.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <queue>
#include <unordered_map>
#include <unordered_set>
#include <utility>

namespace sfcarve {
namespace {

// Bit pattern of a coordinate with -0.0 folded onto +0.0.
uint64_t bitsOf(double x) {
  if (x == 0.0) x = 0.0;
  uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

// A cell of the welding grid.
struct CellKey {
  int64_t i, j, k;
  bool operator==(const CellKey& o) const { return i == o.i && j == o.j && k == o.k; }
};
inline uint64_t hashCell(const CellKey& c) {
  uint64_t h = static_cast<uint64_t>(c.i) * 0x9E3779B97F4A7C15ull;
  h ^= (static_cast<uint64_t>(c.j) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2)) *
       0xC2B2AE3D27D4EB4Full;
  h ^= (static_cast<uint64_t>(c.k) + 0x165667B19E3779F9ull + (h << 6) + (h >> 2)) *
       0x94D049BB133111EBull;
  return h ^ (h >> 31);
}

// The welding grid cell of point x (cells of 1 / inv).
inline CellKey cellOf(const Eigen::Vector3d& x, double inv) {
  return {int64_t(std::floor(x.x() * inv)), int64_t(std::floor(x.y() * inv)),
          int64_t(std::floor(x.z() * inv))};
}

// Open-addressing map from grid cell to the head of a list of point indices (no erase). A slot
// holds only the head; its cell is that point's cell (cellOf), so no keys are stored.
class CellTable {
 public:
  CellTable(size_t expected, const std::vector<Eigen::Vector3d>& xs, double inv)
      : xs_(xs), inv_(inv) {
    size_t cap = 16;
    while (cap < 2 * expected) cap *= 2;
    heads_.assign(cap, -1);
    mask_ = cap - 1;
  }
  // The list head of cell c, -1 when the cell has none.
  int32_t find(const CellKey& c) const {
    for (size_t s = hashCell(c) & mask_;; s = (s + 1) & mask_) {
      if (heads_[s] < 0) return -1;
      if (cellOf(xs_[heads_[s]], inv_) == c) return heads_[s];
    }
  }
  // The head slot of cell c, created empty (-1) when missing; the caller then stores a point of
  // cell c in it. Keep at most `expected` cells.
  int32_t* slot(const CellKey& c) {
    for (size_t s = hashCell(c) & mask_;; s = (s + 1) & mask_) {
      if (heads_[s] < 0 || cellOf(xs_[heads_[s]], inv_) == c) return &heads_[s];
    }
  }

 private:
  const std::vector<Eigen::Vector3d>& xs_;
  double inv_;
  std::vector<int32_t> heads_;
  size_t mask_ = 0;
};

inline uint64_t edgeKey(int32_t a, int32_t b) {
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

// Collinear relative to the longest edge (the criterion of topology.cc's zero-area test with a
// larger margin: 1e-9 instead of 1e-12).
bool collinear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, bc = c - b;
  const double l2 = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  return ab.cross(ac).norm() <= 1e-9 * l2;
}

constexpr double kMinSine = 1e-3;  // smallest-angle sine a collapse must keep

// The axis whose coordinate the three points share, or -1.
inline int planeAxis(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                     double tol) {
  for (int ax = 0; ax < 3; ++ax) {
    if (std::abs(a[ax] - b[ax]) <= tol && std::abs(a[ax] - c[ax]) <= tol) return ax;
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

}  // namespace

std::vector<int32_t> weldPoints(const std::vector<Eigen::Vector3d>& xs, double tol) {
  const size_t np = xs.size();
  if (!(tol > 0.0)) {
    std::vector<int32_t> rep(np);
    // Sort by bit pattern (then index): each run of identical coordinates joins its first point.
    std::vector<std::array<uint64_t, 4>> keys(np);
    for (size_t i = 0; i < np; ++i) {
      keys[i] = {bitsOf(xs[i].x()), bitsOf(xs[i].y()), bitsOf(xs[i].z()), uint64_t(i)};
    }
    tbb::parallel_sort(keys.begin(), keys.end());  // keys are distinct: one order
    for (size_t i = 0; i < np;) {
      size_t j = i;
      while (j < np && keys[j][0] == keys[i][0] && keys[j][1] == keys[i][1] &&
             keys[j][2] == keys[i][2]) {
        rep[keys[j][3]] = int32_t(keys[i][3]);
        ++j;
      }
      i = j;
    }
    return rep;
  }
  return PointWelder(xs, tol).rep();
}

// The grid of PointWelder: all points at their first positions in cells of size 16 tol, each
// cell a list through `next`: a point within tol of x lies in the cells meeting
// [x - 1.5 tol, x + 1.5 tol] per axis (at most two per axis, mostly one; the margin covers
// rounding of the cell coordinates). The cell size does not change the result, only how many
// cells are searched. Moved points stay listed at their first cell (skipped by forNear) and
// are found through a small map of their current cells.
struct PointWelder::Impl {
  Impl(const std::vector<Eigen::Vector3d>& points, double tol)
      : xs(points), inv(1.0 / (16.0 * tol)), tol2(tol * tol), m(1.5 * tol),
        cells(points.size(), points, inv), next(points.size(), -1) {}
  const Eigen::Vector3d& pos(int32_t i) const { return moved[i] ? cur.at(i) : xs[i]; }
  // The cell range searched around x.
  void range(const Eigen::Vector3d& x, int64_t lo[3], int64_t hi[3]) const {
    for (int a = 0; a < 3; ++a) {
      lo[a] = int64_t(std::floor((x[a] - m) * inv));
      hi[a] = int64_t(std::floor((x[a] + m) * inv));
    }
  }
  // Calls f(r) for every point r whose current position lies in the cells searched around x
  // (a superset of the points within tol of x). Only after Move (reads `moved`).
  template <class F>
  void forNear(const Eigen::Vector3d& x, F&& f) const {
    int64_t lo[3], hi[3];
    range(x, lo, hi);
    for (int64_t cz = lo[2]; cz <= hi[2]; ++cz)
      for (int64_t cy = lo[1]; cy <= hi[1]; ++cy)
        for (int64_t cx = lo[0]; cx <= hi[0]; ++cx) {
          for (int32_t r = cells.find({cx, cy, cz}); r >= 0; r = next[r]) {
            if (!moved[r]) f(r);
          }
          auto it = movedCells.find({cx, cy, cz});
          if (it != movedCells.end()) {
            for (int32_t r : it->second) f(r);
          }
        }
  }

  const std::vector<Eigen::Vector3d>& xs;
  double inv, tol2, m;
  CellTable cells;
  std::vector<int32_t> next;
  std::vector<uint8_t> moved;  // after the first Move: 1 where the position is in `cur`
  std::unordered_map<int32_t, Eigen::Vector3d> cur;
  std::map<std::array<int64_t, 3>, std::vector<int32_t>> movedCells;  // current cells of `cur`
};

PointWelder::PointWelder(const std::vector<Eigen::Vector3d>& xs, double tol)
    : impl_(std::make_shared<Impl>(xs, tol)) {
  Impl& d = *impl_;
  const size_t np = xs.size();
  const double inv = d.inv, tol2 = d.tol2;
  rep_.resize(np);
  for (size_t i = 0; i < np; ++i) {
    int32_t* head = d.cells.slot(cellOf(xs[i], inv));
    d.next[i] = *head;
    *head = int32_t(i);
  }
  const CellTable& cells = d.cells;
  const std::vector<int32_t>& next = d.next;
  // Points with an earlier point within tol (parallel, read only); only those can join one.
  std::vector<uint8_t> near(np, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, np, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      int64_t lo[3], hi[3];
      const Eigen::Vector3d& x = xs[i];
      d.range(x, lo, hi);
      bool found = false;
      for (int64_t cz = lo[2]; cz <= hi[2] && !found; ++cz)
        for (int64_t cy = lo[1]; cy <= hi[1] && !found; ++cy)
          for (int64_t cx = lo[0]; cx <= hi[0] && !found; ++cx) {
            for (int32_t r = cells.find({cx, cy, cz}); r >= 0 && !found; r = next[r]) {
              found = r < int32_t(i) && (xs[r] - x).squaredNorm() <= tol2;
            }
          }
      near[i] = found;
    }
  });
  // In index order: the earliest representative within tol (representatives: rep[j] == j).
  std::vector<int32_t>& rep = rep_;
  for (size_t i = 0; i < np; ++i) {
    int32_t best = -1;
    if (near[i]) {
      int64_t lo[3], hi[3];
      const Eigen::Vector3d& x = xs[i];
      d.range(x, lo, hi);
      for (int64_t cz = lo[2]; cz <= hi[2]; ++cz)
        for (int64_t cy = lo[1]; cy <= hi[1]; ++cy)
          for (int64_t cx = lo[0]; cx <= hi[0]; ++cx) {
            for (int32_t r = cells.find({cx, cy, cz}); r >= 0; r = next[r]) {
              if (r < int32_t(i) && (best < 0 || r < best) && rep[r] == r &&
                  (xs[r] - x).squaredNorm() <= tol2) {
                best = r;
              }
            }
          }
    }
    rep[i] = best >= 0 ? best : int32_t(i);
  }
}

const Eigen::Vector3d& PointWelder::Position(int32_t i) const {
  return impl_->moved.empty() ? impl_->xs[i] : impl_->pos(i);
}

std::vector<int32_t> PointWelder::Move(const std::vector<int32_t>& ids,
                                       const std::vector<Eigen::Vector3d>& positions,
                                       std::vector<int32_t>* old_rep) {
  Impl& d = *impl_;
  if (d.moved.empty()) d.moved.assign(d.xs.size(), 0);
  std::vector<Eigen::Vector3d> before(ids.size());
  std::unordered_map<int32_t, size_t> movedNow;
  for (size_t k = 0; k < ids.size(); ++k) {
    before[k] = d.pos(ids[k]);
    d.moved[ids[k]] = 1;
    d.cur[ids[k]] = positions[k];
    movedNow[ids[k]] = k;
  }
  d.movedCells.clear();
  for (const auto& [i, x] : d.cur) {
    const CellKey c = cellOf(x, d.inv);
    d.movedCells[{c.i, c.j, c.k}].push_back(i);
  }
  // A point's representative depends only on the positions and roles (representative or not) of
  // the earlier points within tol. So it is computed again for the moved points and for every
  // later point within tol of a moved point (before or after moving) or of a point whose role
  // changed, in index order (each depends only on earlier ones); no other point can change.
  std::priority_queue<int32_t, std::vector<int32_t>, std::greater<int32_t>> heap;
  std::unordered_set<int32_t> queued;
  for (int32_t i : ids) {
    if (queued.insert(i).second) heap.push(i);
  }
  auto enqueueNear = [&](const Eigen::Vector3d& x, int32_t after) {
    d.forNear(x, [&](int32_t j) {
      if (j > after && (d.pos(j) - x).squaredNorm() <= d.tol2 && queued.insert(j).second) {
        heap.push(j);
      }
    });
  };
  std::vector<int32_t> changed;
  old_rep->clear();
  while (!heap.empty()) {
    const int32_t i = heap.top();
    heap.pop();
    const Eigen::Vector3d& x = d.pos(i);
    int32_t best = -1;
    d.forNear(x, [&](int32_t r) {
      if (r < i && (best < 0 || r < best) && rep_[r] == r &&
          (d.pos(r) - x).squaredNorm() <= d.tol2) {
        best = r;
      }
    });
    const int32_t nr = best >= 0 ? best : i;
    const bool wasRep = rep_[i] == i, isRep = nr == i;
    if (nr != rep_[i]) {
      changed.push_back(i);
      old_rep->push_back(rep_[i]);
      rep_[i] = nr;
    }
    const auto it = movedNow.find(i);
    if (it != movedNow.end()) {
      enqueueNear(before[it->second], i);
      enqueueNear(x, i);
    } else if (wasRep != isRep) {
      enqueueNear(x, i);
    }
  }
  return changed;
}

namespace {

// The canonical key of a non-degenerate triangle: its indices ascending, and +1 when that order
// is a rotation of the triangle's (same orientation), else -1.
inline std::array<int32_t, 3> sortedKey(std::array<int32_t, 3> t, int8_t* sign) {
  while (t[0] > t[1] || t[0] > t[2]) std::rotate(t.begin(), t.begin() + 1, t.end());
  *sign = t[1] < t[2] ? 1 : -1;
  return {t[0], std::min(t[1], t[2]), std::max(t[1], t[2])};
}

inline bool degenerate(const std::array<int32_t, 3>& t) {
  return t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
}

// Per triangle of `tris`: 1 when dropDegenerateAndCancelling keeps it. Triangles with the same
// three points share their lowest point: they are bucketed by it (counting sort, triangle order
// kept in a bucket) and each bucket is matched on its own, in parallel.
std::vector<uint8_t> keptFlags(const TriangleList& tris) {
  const size_t nt = tris.size();
  std::vector<uint8_t> keep(nt, 0);
  int32_t top = -1;
  for (const auto& t : tris) top = std::max({top, t[0], t[1], t[2]});
  const size_t nb = size_t(top) + 1;
  std::vector<int32_t> start(nb + 1, 0);
  for (size_t i = 0; i < nt; ++i) {
    const auto& t = tris[i];
    if (degenerate(t)) continue;
    keep[i] = 1;
    ++start[size_t(std::min({t[0], t[1], t[2]})) + 1];
  }
  for (size_t b = 0; b < nb; ++b) start[b + 1] += start[b];
  std::vector<int32_t> bucket(size_t(start[nb]));
  {
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < nt; ++i) {
      if (!keep[i]) continue;
      const auto& t = tris[i];
      bucket[size_t(fill[std::min({t[0], t[1], t[2]})]++)] = int32_t(i);
    }
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nb, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
    std::vector<std::array<int32_t, 4>> keys;  // min(b,c), max(b,c), sign, triangle
    std::vector<int32_t> pos, neg;
    int8_t sg;
    for (size_t b = r.begin(); b != r.end(); ++b) {
      const int32_t n0 = start[b], n1 = start[b + 1];
      if (n1 - n0 < 2) continue;
      keys.clear();
      for (int32_t k = n0; k < n1; ++k) {
        const int32_t f = bucket[size_t(k)];
        const auto key = sortedKey(tris[size_t(f)], &sg);
        keys.push_back({key[1], key[2], sg, f});
      }
      std::sort(keys.begin(), keys.end(), [](const auto& x, const auto& y) {
        return x[0] != y[0] ? x[0] < y[0] : x[1] != y[1] ? x[1] < y[1] : x[3] < y[3];
      });
      for (size_t i = 0; i < keys.size();) {
        size_t j = i + 1;
        while (j < keys.size() && keys[j][0] == keys[i][0] && keys[j][1] == keys[i][1]) ++j;
        if (j - i > 1) {
          pos.clear();
          neg.clear();
          for (size_t k = i; k < j; ++k) (keys[k][2] > 0 ? pos : neg).push_back(keys[k][3]);
          for (size_t k = 0; k < std::min(pos.size(), neg.size()); ++k) {
            keep[size_t(pos[k])] = keep[size_t(neg[k])] = 0;
          }
        }
        i = j;
      }
    }
  });
  return keep;
}

}  // namespace

TriangleList dropDegenerateAndCancelling(const TriangleList& in) {
  const std::vector<uint8_t> keep = keptFlags(in);
  TriangleList out;
  out.reserve(in.size());
  for (size_t i = 0; i < in.size(); ++i) {
    if (keep[i]) out.push_back(in[i]);
  }
  return out;
}

namespace {

// Whether the n triangles triAt(0..n-1) around point u form one closed, consistently oriented
// fan: (u, a, b) maps a -> b, every a distinct and one cycle through all of them.
template <class TriAt>
bool oneFan(int32_t u, int32_t n, TriAt&& triAt, std::vector<std::pair<int32_t, int32_t>>* next) {
  next->clear();
  bool ok = true;
  for (int32_t s = 0; s < n && ok; ++s) {
    const auto& t = triAt(s);
    int k = 0;
    while (t[k] != u) ++k;
    const int32_t a = t[(k + 1) % 3];
    for (const auto& p : *next) ok = ok && p.first != a;
    next->emplace_back(a, t[(k + 2) % 3]);
  }
  if (ok) {  // one cycle through all of them
    const int32_t v0 = (*next)[0].first;
    int32_t v = v0;
    size_t steps = 0;
    do {
      int32_t w = -1;
      for (const auto& p : *next) {
        if (p.first == v) {
          w = p.second;
          break;
        }
      }
      if (w < 0) break;
      v = w;
      ++steps;
    } while (v != v0 && steps <= next->size());
    ok = steps == next->size() && v == v0;
  }
  return ok;
}

}  // namespace

std::vector<uint8_t> nonManifoldPoints(const TriangleList& tris, size_t np) {
  // Incidences in CSR form (a triangle with a repeated point is listed once per corner).
  std::vector<int32_t> start(np + 1, 0);
  bool anyDegenerate = false;
  for (const auto& t : tris) {
    anyDegenerate = anyDegenerate || degenerate(t);
    for (int k = 0; k < 3; ++k) ++start[size_t(t[k]) + 1];
  }
  for (size_t u = 0; u < np; ++u) start[u + 1] += start[u];
  std::vector<int32_t> inc(size_t(start.back()));
  {
    std::vector<int32_t> fill(start.begin(), start.end() - 1);
    for (size_t f = 0; f < tris.size(); ++f)
      for (int k = 0; k < 3; ++k) inc[size_t(fill[tris[f][k]]++)] = int32_t(f);
  }
  std::vector<uint8_t> bad(np, 0);
  if (anyDegenerate) {
    // Edges of more than two triangles, counted over the whole list (a repeated point gives
    // edges like (a, a) and an edge used twice by one triangle).
    std::vector<uint64_t> edges;
    edges.reserve(3 * tris.size());
    for (const auto& t : tris)
      for (int e = 0; e < 3; ++e) {
        const int32_t a = t[e], b = t[(e + 1) % 3];
        edges.push_back(edgeKey(std::min(a, b), std::max(a, b)));
      }
    tbb::parallel_sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
      size_t j = i + 1;
      while (j < edges.size() && edges[j] == edges[i]) ++j;
      if (j - i > 2) {
        bad[edges[i] >> 32] = 1;
        bad[edges[i] & 0xffffffffu] = 1;
      }
      i = j;
    }
  }
  // Per point (parallel; reads only its own triangles): without repeated points, edge (u, v) is
  // used by as many triangles as v occurs among the other points of u's triangles, so u is an
  // end of an edge of more than two triangles when some v occurs three times there (v's own
  // test finds u likewise). Else pinch points: a point whose triangles form more than one fan
  // (two sheets of the cavity touching at a point, e.g. at the end of a pinched box edge).
  auto test = [&](const tbb::blocked_range<size_t>& r) {
    std::vector<std::pair<int32_t, int32_t>> next;  // (a, b) of each triangle (u, a, b)
    std::vector<int32_t> others;
    for (size_t u = r.begin(); u != r.end(); ++u) {
      const int32_t n0 = start[u], n1 = start[u + 1];
      if (!anyDegenerate && n1 - n0 >= 2) {
        others.clear();
        for (int32_t s = n0; s < n1; ++s) {
          for (int32_t v : tris[size_t(inc[size_t(s)])])
            if (v != int32_t(u)) others.push_back(v);
        }
        std::sort(others.begin(), others.end());
        for (size_t k = 0; k + 2 < others.size(); ++k) {
          if (others[k] == others[k + 2]) {
            bad[u] = 1;
            break;
          }
        }
      }
      if (bad[u] || n1 - n0 < 3) continue;
      const bool ok = oneFan(int32_t(u), n1 - n0,
                             [&](int32_t s) -> const std::array<int32_t, 3>& {
                               return tris[size_t(inc[size_t(n0 + s)])];
                             },
                             &next);
      if (!ok) bad[u] = 1;
    }
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, np, 4096), test);
  return bad;
}

WeldedTriangles::WeldedTriangles(const TriangleList& tris, const std::vector<int32_t>& rep)
    : tris_(tris) {
  TriangleList kept;
  {
    TriangleList mapped(tris.size());
    for (size_t f = 0; f < tris.size(); ++f) {
      const auto& t = tris[f];
      mapped[f] = {rep[t[0]], rep[t[1]], rep[t[2]]};
    }
    keep_ = keptFlags(mapped);
    kept.reserve(mapped.size());
    for (size_t f = 0; f < mapped.size(); ++f) {
      if (keep_[f]) kept.push_back(mapped[f]);
    }
  }
  bad_ = nonManifoldPoints(kept, rep.size());
}

TriangleList WeldedTriangles::Kept(const std::vector<int32_t>& rep) const {
  TriangleList out;
  out.reserve(tris_.size());
  for (size_t f = 0; f < tris_.size(); ++f) {
    if (!keep_[f]) continue;
    const auto& t = tris_[f];
    out.push_back({rep[t[0]], rep[t[1]], rep[t[2]]});
  }
  return out;
}

void WeldedTriangles::Update(const std::vector<int32_t>& rep, const std::vector<int32_t>& changed,
                             const std::vector<int32_t>& old_rep) {
  if (changed.empty()) return;
  const size_t np = rep.size(), nt = tris_.size();
  auto mapped = [&](size_t f) -> std::array<int32_t, 3> {
    const auto& t = tris_[f];
    return {rep[t[0]], rep[t[1]], rep[t[2]]};
  };
  std::vector<uint8_t> flag(np, 0);
  std::unordered_map<int32_t, int32_t> oldOf;
  for (size_t k = 0; k < changed.size(); ++k) {
    flag[changed[k]] = 1;
    oldOf[changed[k]] = old_rep[k];
  }
  auto oldMapped = [&](size_t f) -> std::array<int32_t, 3> {
    std::array<int32_t, 3> t = tris_[f];
    for (int k = 0; k < 3; ++k) t[k] = flag[t[k]] ? oldOf.at(t[k]) : rep[t[k]];
    return t;
  };
  // The triangles with a changed point, and the groups (same three points) they leave or join:
  // only those triangles' kept flags can change (the matching of cancelling pairs in a group
  // depends on nothing else).
  std::vector<int32_t> tc;
  for (size_t f = 0; f < nt; ++f) {
    const auto& t = tris_[f];
    if (flag[t[0]] | flag[t[1]] | flag[t[2]]) tc.push_back(int32_t(f));
  }
  std::vector<std::array<int32_t, 3>> keys;
  int8_t sg;
  for (int32_t f : tc) {
    const auto o = oldMapped(f), w = mapped(f);
    if (!degenerate(o)) keys.push_back(sortedKey(o, &sg));
    if (!degenerate(w)) keys.push_back(sortedKey(w, &sg));
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<uint8_t> lead(np, 0);
  for (const auto& k : keys) lead[k[0]] = 1;
  std::vector<std::pair<std::array<int32_t, 3>, int32_t>> members;  // (key, triangle), sorted
  std::vector<int8_t> memberSign;
  for (size_t f = 0; f < nt; ++f) {
    const auto w = mapped(f);
    if (degenerate(w) || !lead[std::min({w[0], w[1], w[2]})]) continue;
    const auto k = sortedKey(w, &sg);
    if (std::binary_search(keys.begin(), keys.end(), k)) members.emplace_back(k, int32_t(f));
  }
  std::sort(members.begin(), members.end());
  std::vector<std::pair<int32_t, uint8_t>> newKeep;  // (triangle, kept), sorted below
  std::vector<int32_t> pos, neg;
  for (size_t i = 0; i < members.size();) {
    size_t j = i + 1;
    while (j < members.size() && members[j].first == members[i].first) ++j;
    pos.clear();
    neg.clear();
    for (size_t k = i; k < j; ++k) {
      const int32_t f = members[k].second;
      sortedKey(mapped(f), &sg);
      (sg > 0 ? pos : neg).push_back(f);
    }
    const size_t pairs = std::min(pos.size(), neg.size());
    for (size_t k = 0; k < pos.size(); ++k) newKeep.emplace_back(pos[k], k >= pairs);
    for (size_t k = 0; k < neg.size(); ++k) newKeep.emplace_back(neg[k], k >= pairs);
    i = j;
  }
  for (int32_t f : tc) {
    if (degenerate(mapped(f))) newKeep.emplace_back(f, 0);
  }
  std::sort(newKeep.begin(), newKeep.end());
  // The points whose kept triangles change: their non-manifold flags are computed again.
  std::vector<int32_t> us;
  for (const auto& [f, k] : newKeep) {
    const bool inTc = std::binary_search(tc.begin(), tc.end(), f);
    if (inTc || k != keep_[f]) {
      if (keep_[f]) {
        for (int32_t v : oldMapped(f)) us.push_back(v);
      }
      if (k) {
        for (int32_t v : mapped(f)) us.push_back(v);
      }
    }
    keep_[f] = k;
  }
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  us.erase(std::unique(us.begin(), us.end()), us.end());
  std::fill(flag.begin(), flag.end(), 0);
  for (int32_t u : us) flag[u] = 1;
  std::vector<std::vector<int32_t>> around(us.size());  // kept triangles of us[i], in order
  for (size_t f = 0; f < nt; ++f) {
    if (!keep_[f]) continue;
    const auto w = mapped(f);
    for (int k = 0; k < 3; ++k) {
      if (!flag[w[k]]) continue;
      around[std::lower_bound(us.begin(), us.end(), w[k]) - us.begin()].push_back(int32_t(f));
    }
  }
  // nonManifoldPoints at each such point from its own triangles: an edge (u, v) of more than two
  // triangles, else (three or more triangles) not one fan.
  std::vector<int32_t> others;
  std::vector<std::pair<int32_t, int32_t>> next;
  std::vector<std::array<int32_t, 3>> ts;
  for (size_t i = 0; i < us.size(); ++i) {
    const int32_t u = us[i];
    ts.clear();
    others.clear();
    for (int32_t f : around[i]) {
      ts.push_back(mapped(f));
      for (int32_t v : ts.back())
        if (v != u) others.push_back(v);
    }
    std::sort(others.begin(), others.end());
    bool b = false;
    for (size_t k = 0; k + 2 < others.size() && !b; ++k) b = others[k] == others[k + 2];
    if (!b && ts.size() >= 3) {
      b = !oneFan(u, int32_t(ts.size()),
                  [&](int32_t s) -> const std::array<int32_t, 3>& { return ts[s]; }, &next);
    }
    bad_[u] = b;
  }
}

size_t repairCaps(const std::vector<Eigen::Vector3d>& xs, TriangleList* tris) {
  size_t repaired = 0;
  std::vector<std::pair<uint64_t, int32_t>> owner;  // (directed edge, triangle), sorted
  std::vector<uint8_t> capPoint;
  // The triangle of directed edge e (the last one in triangle order when several), or -1.
  auto ownerOf = [&owner](uint64_t e) {
    auto it = std::upper_bound(owner.begin(), owner.end(),
                               std::make_pair(e, std::numeric_limits<int32_t>::max()));
    if (it == owner.begin() || (it - 1)->first != e) return int32_t(-1);
    return (it - 1)->second;
  };
  for (int pass = 0; pass < 4; ++pass) {
    // Only a pass with a collinear triangle can change anything.
    std::vector<int32_t> caps;
    for (size_t f = 0; f < tris->size(); ++f) {
      const auto& t = (*tris)[f];
      if (collinear(xs[t[0]], xs[t[1]], xs[t[2]])) caps.push_back(int32_t(f));
    }
    if (caps.empty()) break;
    // Every edge looked up below has a point of a cap triangle at one end: index just those.
    capPoint.assign(xs.size(), 0);
    for (int32_t f : caps)
      for (int k = 0; k < 3; ++k) capPoint[(*tris)[f][k]] = 1;
    owner.clear();
    for (size_t f = 0; f < tris->size(); ++f)
      for (int e = 0; e < 3; ++e) {
        const int32_t p = (*tris)[f][e], q = (*tris)[f][(e + 1) % 3];
        if (capPoint[p] || capPoint[q]) owner.emplace_back(edgeKey(p, q), int32_t(f));
      }
    tbb::parallel_sort(owner.begin(), owner.end());  // (edge, triangle) pairs are distinct
    std::vector<uint8_t> dead(tris->size(), 0), touched(tris->size(), 0);
    TriangleList added;
    bool changed = false;
    for (int32_t f : caps) {
      if (touched[f]) continue;
      const auto t = (*tris)[f];
      // The longest edge (a, b); c, collinear, lies on it.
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
      const int32_t g = ownerOf(edgeKey(b, a));
      if (g < 0 || touched[g]) continue;
      const auto& u = (*tris)[g];
      int32_t d = -1;
      for (int k = 0; k < 3; ++k) {
        if (u[k] != a && u[k] != b) d = u[k];
      }
      if (d < 0 || d == c || ownerOf(edgeKey(c, d)) >= 0 || ownerOf(edgeKey(d, c)) >= 0) continue;
      if (collinear(xs[b], xs[c], xs[d]) || collinear(xs[c], xs[a], xs[d])) continue;
      dead[f] = dead[g] = 1;
      touched[f] = touched[g] = 1;
      added.push_back({b, c, d});
      added.push_back({c, a, d});
      ++repaired;
      changed = true;
    }
    if (!changed) break;
    TriangleList next;
    next.reserve(tris->size());
    for (size_t f = 0; f < tris->size(); ++f) {
      if (!dead[f]) next.push_back((*tris)[f]);
    }
    next.insert(next.end(), added.begin(), added.end());
    *tris = std::move(next);
  }
  return repaired;
}

size_t simplifyPlanar(const std::vector<Eigen::Vector3d>& xs, TriangleList* tris,
                      double plane_tol) {
  const size_t np = xs.size();
  TriangleList& t = *tris;
  std::vector<uint8_t> alive(t.size(), 1);
  std::vector<std::vector<int32_t>> inc(np);
  {
    std::vector<int32_t> count(np, 0);
    for (const auto& tf : t)
      for (int k = 0; k < 3; ++k) ++count[tf[k]];
    for (size_t v = 0; v < np; ++v) inc[v].reserve(size_t(count[v]));
  }
  for (size_t f = 0; f < t.size(); ++f)
    for (int k = 0; k < 3; ++k) inc[t[f][k]].push_back(int32_t(f));
  std::vector<int8_t> axisOf(t.size()), signOf(t.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, t.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
    for (size_t f = r.begin(); f != r.end(); ++f) {
      const int ax = planeAxis(xs[t[f][0]], xs[t[f][1]], xs[t[f][2]], plane_tol);
      axisOf[f] = int8_t(ax);
      signOf[f] = ax < 0 ? 0 : (area2(xs[t[f][0]], xs[t[f][1]], xs[t[f][2]], ax) > 0 ? 1 : -1);
    }
  });
  // Scratch.
  // mark[v] == stamp: v is a neighbour of the current u; seen[v] == stamp2: v was counted for
  // the current target w.
  std::vector<int32_t> next(np, -1), mark(np, -1), seen(np, -1);
  int32_t stamp = 0, stamp2 = 0;
  size_t collapses = 0;
  std::vector<int32_t> ring, cycle, moved;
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
      cycle.clear();
      if (ok) {  // ring in fan order
        int32_t v = ring[0];
        for (size_t s = 0; s < ring.size(); ++s) {
          cycle.push_back(v);
          v = next[v];
        }
      }
      for (int32_t a : ring) next[a] = -1;
      if (!ok) continue;
      ++stamp;
      for (int32_t f : fu)
        for (int k = 0; k < 3; ++k)
          if (t[f][k] != u) mark[t[f][k]] = stamp;
      int32_t bestW = -1;
      double bestQ = kMinSine;
      const size_t m = cycle.size();
      for (size_t ci = 0; ci < m; ++ci) {
        const int32_t w = cycle[ci];
        // w must lie in every plane around u.
        bool inPlanes = true;
        for (int ax = 0; ax < 3; ++ax)
          if (sgn[ax] != 0 && std::abs(xs[w][ax] - xs[u][ax]) > plane_tol) inPlanes = false;
        if (!inPlanes) continue;
        // The conditions below are independent: the cheap ones first, the link test (which
        // reads w's triangles) only for a target that would be taken.
        const int32_t l = cycle[(ci + m - 1) % m], r = cycle[(ci + 1) % m];
        if (l == r) continue;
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
        if (!(q > bestQ)) continue;
        // Link condition: common neighbours are exactly the fan neighbours of w in the ring.
        int common = 0;
        bool linkOk = true;
        ++stamp2;
        for (int32_t f : inc[w])
          for (int k = 0; k < 3; ++k) {
            const int32_t v = t[f][k];
            if (v == w || mark[v] != stamp || seen[v] == stamp2) continue;
            seen[v] = stamp2;
            ++common;
            if (v != l && v != r) linkOk = false;
          }
        if (!linkOk || common != 2) continue;
        bestQ = q;
        bestW = w;
      }
      if (bestW < 0) continue;
      // Collapse u -> bestW.
      const int32_t w = bestW;
      moved.clear();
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
  TriangleList out;
  out.reserve(t.size());
  for (size_t f = 0; f < t.size(); ++f)
    if (alive[f]) out.push_back(t[f]);
  t = std::move(out);
  return collapses;
}

std::vector<int32_t> compactPoints(TriangleList* tris, size_t num_points) {
  std::vector<int32_t> remap(num_points, -1), old;
  for (auto& t : *tris) {
    for (int k = 0; k < 3; ++k) {
      int32_t& r = remap[t[k]];
      if (r < 0) {
        r = int32_t(old.size());
        old.push_back(t[k]);
      }
      t[k] = r;
    }
  }
  return old;
}

}  // namespace sfcarve
