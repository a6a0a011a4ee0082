// Faces after welding (mesh_cleanup.h): degenerate and cancelling triangles, pinch points
// (nonManifoldPoints) and their local update (WeldedTriangles).
#include "sfcarve/geometry/mesh_cleanup.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <unordered_map>
#include <utility>
#include <vector>

#include "sfcarve/geometry/detail/edge_key.h"

namespace sfcarve {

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

}  // namespace sfcarve
