// Surface clean-up after welding (mesh_cleanup.h): cap repair, planar simplification and
// point compaction.
#include "sfcarve/geometry/mesh_cleanup.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "sfcarve/geometry/detail/edge_key.h"

namespace sfcarve {
namespace {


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
