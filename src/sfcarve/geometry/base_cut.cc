#include "sfcarve/geometry/base_cut.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"

namespace sfcarve {

bool BaseCutOptions::IsValid(std::string* error) const {
  if (!(depth_mm >= 0.0) || !std::isfinite(depth_mm)) {
    if (error) *error = "BaseCutOptions::depth_mm must be >= 0 mm";
    return false;
  }
  return true;
}

namespace {

using V2 = Eigen::Vector2d;

double cross(const V2& a, const V2& b, const V2& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

double loopArea(const std::vector<V2>& l) {
  double a = 0;
  for (size_t i = 0; i < l.size(); ++i) {
    const V2& p = l[i];
    const V2& q = l[(i + 1) % l.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

// Even-odd point-in-polygon test.
bool inside(const std::vector<V2>& l, const V2& q) {
  bool in = false;
  for (size_t i = 0, j = l.size() - 1; i < l.size(); j = i++) {
    const V2& a = l[i];
    const V2& b = l[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) &&
        q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

// Closed triangle test (points on the boundary count), for a CCW triangle a b c.
bool inTriangle(const V2& a, const V2& b, const V2& c, const V2& q) {
  return cross(a, b, q) >= 0 && cross(b, c, q) >= 0 && cross(c, a, q) >= 0;
}

// Ear clipping of one simple polygon given as node ids into `pts` (counter-clockwise; may
// contain repeated positions from hole bridges). Appends CCW triangles of ids.
void earClip(const std::vector<V2>& pts, std::vector<int32_t> poly,
             std::vector<std::array<int32_t, 3>>* out) {
  size_t n = poly.size();
  if (n < 3) return;
  std::vector<size_t> prv(n), nxt(n);
  for (size_t i = 0; i < n; ++i) {
    prv[i] = (i + n - 1) % n;
    nxt[i] = (i + 1) % n;
  }
  auto P = [&](size_t i) -> const V2& { return pts[size_t(poly[i])]; };
  auto isEar = [&](size_t i, bool strict) {
    const size_t a = prv[i], c = nxt[i];
    if (!(cross(P(a), P(i), P(c)) > 0)) return false;
    if (!strict) return true;
    for (size_t k = nxt[c]; k != a; k = nxt[k]) {
      const V2& q = P(k);
      if (q == P(a) || q == P(i) || q == P(c)) continue;
      // Only non-convex nodes can lie inside an ear; the closed test covers collinear ones.
      if (cross(P(prv[k]), q, P(nxt[k])) > 0) continue;
      if (inTriangle(P(a), P(i), P(c), q)) return false;
    }
    return true;
  };
  size_t cur = 0, since_clip = 0;
  int pass = 0;  // 0 strict ears, 1 any convex vertex, 2 any vertex (degenerate leftovers)
  while (n > 3) {
    bool clip = false;
    if (pass == 2) clip = true;
    else clip = isEar(cur, pass == 0);
    if (clip) {
      out->push_back({poly[prv[cur]], poly[cur], poly[nxt[cur]]});
      nxt[prv[cur]] = nxt[cur];
      prv[nxt[cur]] = prv[cur];
      cur = prv[cur];
      --n;
      since_clip = 0;
      pass = 0;
      continue;
    }
    cur = nxt[cur];
    if (++since_clip > n) {
      ++pass;
      since_clip = 0;
    }
  }
  out->push_back({poly[prv[cur]], poly[cur], poly[nxt[cur]]});
}

// Splices `hole` (clockwise node ids) into `poly` (counter-clockwise) by a bridge from the
// hole's rightmost vertex to a visible polygon vertex (ray cast towards +x).
void bridgeHole(const std::vector<V2>& pts, std::vector<int32_t>* poly,
                const std::vector<int32_t>& hole) {
  size_t mi = 0;
  for (size_t i = 1; i < hole.size(); ++i) {
    const V2& a = pts[size_t(hole[i])];
    const V2& b = pts[size_t(hole[mi])];
    if (a.x() > b.x() || (a.x() == b.x() && a.y() < b.y())) mi = i;
  }
  const V2 M = pts[size_t(hole[mi])];
  const size_t n = poly->size();
  auto Q = [&](size_t i) -> const V2& { return pts[size_t((*poly)[i % n])]; };
  double best_x = std::numeric_limits<double>::infinity();
  size_t best = n;  // polygon node to bridge to
  for (size_t i = 0; i < n; ++i) {
    const V2& a = Q(i);
    const V2& b = Q(i + 1);
    // Edges of a CCW outer loop cross the ray from below to above on its right side;
    // a vertex exactly on the ray is a candidate by itself.
    if (a.y() == M.y() && a.x() >= M.x() && a.x() < best_x) {
      best_x = a.x();
      best = i;
      continue;
    }
    if ((a.y() < M.y()) == (b.y() < M.y()) || a.y() == b.y()) continue;
    const double x = a.x() + (M.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
    if (x < M.x() || x >= best_x) continue;
    best_x = x;
    best = (a.x() > b.x()) ? i : (i + 1) % n;
  }
  if (best == n) {  // no hit (should not happen for a hole inside its outer loop): nearest
    double d = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i)
      if ((Q(i) - M).squaredNorm() < d) {
        d = (Q(i) - M).squaredNorm();
        best = i;
      }
  } else if (Q(best).y() != M.y() || Q(best).x() != best_x) {
    // The hit is inside an edge: a reflex vertex inside the triangle (M, I, P) may block the
    // bridge; then the one with the smallest angle to the ray is visible.
    const V2 I(best_x, M.y());
    const V2 Pp = Q(best);
    V2 a = M, b = I, c = Pp;
    if (cross(a, b, c) < 0) std::swap(b, c);
    double best_ang = std::numeric_limits<double>::infinity(), best_d = best_ang;
    size_t pick = best;
    for (size_t i = 0; i < n; ++i) {
      const V2& q = Q(i);
      if (i == best || q == Pp) continue;
      if (cross(Q(i + n - 1), q, Q(i + 1)) > 0) continue;  // convex
      if (!inTriangle(a, b, c, q)) continue;
      const V2 d = q - M;
      const double ang = std::atan2(std::abs(d.y()), d.x());
      if (ang < best_ang || (ang == best_ang && d.squaredNorm() < best_d)) {
        best_ang = ang;
        best_d = d.squaredNorm();
        pick = i;
      }
    }
    best = pick;
  }
  std::vector<int32_t> out;
  out.reserve(n + hole.size() + 2);
  for (size_t i = 0; i <= best; ++i) out.push_back((*poly)[i]);
  for (size_t k = 0; k <= hole.size(); ++k) out.push_back(hole[(mi + k) % hole.size()]);
  for (size_t i = best; i < n; ++i) out.push_back((*poly)[i]);
  *poly = std::move(out);
}

}  // namespace

std::vector<std::array<int32_t, 3>> triangulatePolygon(const std::vector<std::vector<V2>>& loops) {
  std::vector<V2> pts;
  std::vector<std::vector<int32_t>> ids(loops.size());
  std::vector<double> area(loops.size());
  for (size_t l = 0; l < loops.size(); ++l) {
    for (const V2& p : loops[l]) {
      ids[l].push_back(int32_t(pts.size()));
      pts.push_back(p);
    }
    area[l] = loopArea(loops[l]);
  }
  // Each hole belongs to the smallest outer loop containing it.
  std::vector<std::vector<size_t>> holes_of(loops.size());
  for (size_t h = 0; h < loops.size(); ++h) {
    if (!(area[h] < 0) || loops[h].size() < 3) continue;
    size_t owner = loops.size();
    // The hole's first vertex is tested against every outer loop.
    for (size_t o = 0; o < loops.size(); ++o) {
      if (!(area[o] > 0) || loops[o].size() < 3) continue;
      if (inside(loops[o], loops[h][0]) && (owner == loops.size() || area[o] < area[owner]))
        owner = o;
    }
    if (owner == loops.size())
      throwError(ErrorCode::kInternal, "base cut: a hole of the section lies in no outer loop");
    holes_of[owner].push_back(h);
  }
  std::vector<std::array<int32_t, 3>> out;
  for (size_t o = 0; o < loops.size(); ++o) {
    if (!(area[o] > 0) || loops[o].size() < 3) continue;
    std::vector<int32_t> poly = ids[o];
    std::vector<size_t> hs = holes_of[o];
    auto maxX = [&](size_t h) {
      double m = -std::numeric_limits<double>::infinity();
      for (const V2& p : loops[h]) m = std::max(m, p.x());
      return m;
    };
    std::stable_sort(hs.begin(), hs.end(), [&](size_t a, size_t b) { return maxX(a) > maxX(b); });
    for (size_t h : hs) bridgeHole(pts, &poly, ids[h]);
    earClip(pts, poly, &out);
  }
  return out;
}

BaseCutResult cutBase(const TriMesh& mesh, const BaseCutOptions& o) {
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  BaseCutResult r;
  r.depth_mm = o.depth_mm;
  Eigen::Vector3d lo, hi;
  if (!mesh.bounds(&lo, &hi)) throwError(ErrorCode::kBadInput, "base cut: the mesh is empty");
  r.plane_z = lo.z() + o.depth_mm;
  if (!(r.plane_z < hi.z())) {
    std::ostringstream m;
    m << "a base cut of " << o.depth_mm << " mm removes the whole model (height " << hi.z() - lo.z()
      << " mm)";
    throwError(ErrorCode::kNothingToCarve, m.str());
  }
  if (o.depth_mm == 0.0) {
    r.mesh = mesh;
    return r;
  }
  const double p = r.plane_z;
  TriMesh& out = r.mesh;
  out.vertices = mesh.vertices;
  // Vertices within a rounding distance of the plane are put on it (no sliver triangles).
  const double snap = 1e-9 * std::max(1.0, (hi - lo).maxCoeff());
  std::vector<double> d(mesh.vertices.size());
  for (size_t i = 0; i < d.size(); ++i) {
    d[i] = mesh.vertices[i].z() - p;
    if (std::abs(d[i]) <= snap) {
      d[i] = 0.0;
      out.vertices[i].z() = p;
    }
  }
  std::map<std::pair<int32_t, int32_t>, int32_t> cut_vertex;
  auto cutAt = [&](int32_t a, int32_t b) {
    const auto key = std::minmax(a, b);
    auto it = cut_vertex.find(key);
    if (it != cut_vertex.end()) return it->second;
    // Interpolate from the lower id so both triangles of the edge get the same point.
    const int32_t u = key.first, v = key.second;
    const double t = d[size_t(u)] / (d[size_t(u)] - d[size_t(v)]);
    Eigen::Vector3d q = mesh.vertices[size_t(u)] + t * (mesh.vertices[size_t(v)] - mesh.vertices[size_t(u)]);
    q.z() = p;
    out.vertices.push_back(q);
    const int32_t id = int32_t(out.vertices.size() - 1);
    cut_vertex.emplace(key, id);
    return id;
  };
  std::vector<char> on_plane;  // per output vertex
  for (const auto& t : mesh.triangles) {
    int32_t poly[4];
    int m = 0;
    bool above = false;
    for (int k = 0; k < 3; ++k) {
      const int32_t a = t[size_t(k)], b = t[size_t((k + 1) % 3)];
      const double da = d[size_t(a)], db = d[size_t(b)];
      if (da >= 0) poly[m++] = a;
      above = above || da > 0;
      if ((da > 0 && db < 0) || (da < 0 && db > 0)) poly[m++] = cutAt(a, b);
    }
    if (!above || m < 3) continue;
    out.triangles.push_back({poly[0], poly[1], poly[2]});
    if (m == 4) out.triangles.push_back({poly[0], poly[2], poly[3]});
  }
  // Section loops: boundary edges of the clipped mesh with both ends in the plane.
  std::map<std::pair<int32_t, int32_t>, int> dir;
  for (const auto& t : out.triangles)
    for (int k = 0; k < 3; ++k) ++dir[{t[size_t(k)], t[size_t((k + 1) % 3)]}];
  auto inPlane = [&](int32_t v) { return out.vertices[size_t(v)].z() == p; };
  std::multimap<int32_t, int32_t> next;
  for (const auto& [e, n] : dir) {
    if (dir.count({e.second, e.first})) continue;
    if (inPlane(e.first) && inPlane(e.second))
      for (int k = 0; k < n; ++k) next.emplace(e.first, e.second);
  }
  std::vector<std::vector<int32_t>> loops;
  while (!next.empty()) {
    std::vector<int32_t> loop;
    const int32_t start = next.begin()->first;
    int32_t v = start;
    for (;;) {
      auto it = next.find(v);
      if (it == next.end()) break;
      loop.push_back(v);
      const int32_t w = it->second;
      next.erase(it);
      v = w;
      if (v == start) break;
    }
    if (v != start)
      throwError(ErrorCode::kBadInput,
                 "base cut: the section at z = " + std::to_string(p) +
                     " mm does not close (the mesh is open across the cut plane)");
    loops.push_back(std::move(loop));
  }
  std::vector<std::vector<V2>> xy;
  for (const auto& l : loops) {
    std::vector<V2> q;
    for (int32_t v : l) q.push_back(out.vertices[size_t(v)].head<2>());
    if (loopArea(q) < 0) ++r.cap_holes;
    xy.push_back(std::move(q));
  }
  r.cap_loops = loops.size();
  std::vector<int32_t> flat;
  for (const auto& l : loops) flat.insert(flat.end(), l.begin(), l.end());
  const auto tris = triangulatePolygon(xy);
  for (const auto& t : tris) {
    // CCW seen from above; the cap faces down.
    out.triangles.push_back({flat[size_t(t[0])], flat[size_t(t[2])], flat[size_t(t[1])]});
    const V2 a = out.vertices[size_t(flat[size_t(t[0])])].head<2>();
    r.cap_area_mm2 += 0.5 * cross(a, out.vertices[size_t(flat[size_t(t[1])])].head<2>(),
                                  out.vertices[size_t(flat[size_t(t[2])])].head<2>());
  }
  r.cap_triangles = tris.size();
  // Drop the vertices that are no longer used (those below the plane), keeping the order.
  std::vector<int32_t> remap(out.vertices.size(), -1);
  for (const auto& t : out.triangles)
    for (int32_t v : t) remap[size_t(v)] = 0;
  std::vector<Eigen::Vector3d> kept;
  for (size_t i = 0; i < remap.size(); ++i)
    if (remap[i] == 0) {
      remap[i] = int32_t(kept.size());
      kept.push_back(out.vertices[i]);
    }
  out.vertices = std::move(kept);
  for (auto& t : out.triangles)
    for (auto& v : t) v = remap[size_t(v)];
  r.removed_volume_mm3 = meshMoments(mesh).v - meshMoments(out).v;
  return r;
}

}  // namespace sfcarve
