// Point welding (mesh_cleanup.h): weldPoints and PointWelder, on a hash grid of cells of the
// tolerance.
#include "sfcarve/geometry/mesh_cleanup.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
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

}  // namespace sfcarve
