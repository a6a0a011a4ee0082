#include "sfcarve/verify.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <numeric>
#include <sstream>
#include <utility>

#include "sfcarve/body.h"
#include "sfcarve/error.h"
#include "sfcarve/topology.h"
#include "sfcarve/union_find.h"

namespace sfcarve {

bool VerifyOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!std::isfinite(layer_mm) || layer_mm <= 0.0 || layer_mm > 100.0)
    return fail("layer height must be in (0, 100] mm");
  if (!std::isfinite(pixel_mm) || pixel_mm <= 0.0 || pixel_mm > 100.0)
    return fail("pixel size must be in (0, 100] mm");
  if (!std::isfinite(max_overhang_deg) || max_overhang_deg < 0.0 || max_overhang_deg > 89.0)
    return fail("max overhang must be in [0, 89] degrees");
  if (!std::isfinite(contact_eps_mm) || contact_eps_mm < 0.0 || contact_eps_mm > 100.0)
    return fail("contact eps must be in [0, 100] mm");
  if (!std::isfinite(max_spin_energy)) return fail("max spin energy must be finite");
  if (!std::isfinite(max_axis_angle_deg) || max_axis_angle_deg > 90.0)
    return fail("max axis angle must be <= 90 degrees");
  if (worst_layers < 0 || worst_layers > 1000) return fail("worst layers must be in [0, 1000]");
  return true;
}

namespace {

// ---------------------------------------------------------------------------------------
// Rasters: per row a sorted list of disjoint half-open pixel column ranges [x0, x1).

struct Span {
  int32_t x0, x1;
};

struct Raster {
  std::vector<int32_t> start;  // rows + 1 offsets into spans
  std::vector<Span> spans;

  int rows() const { return int(start.size()) - 1; }
  const Span* begin(int r) const { return spans.data() + start[r]; }
  const Span* end(int r) const { return spans.data() + start[r + 1]; }
  bool rowEmpty(int r) const { return start[r] == start[r + 1]; }
  // Appends a span to the current (last) row, merging with a touching predecessor.
  void add(int32_t x0, int32_t x1) {
    if (x1 <= x0) return;
    if (int(spans.size()) > start.back() && spans.back().x1 >= x0) {
      spans.back().x1 = std::max(spans.back().x1, x1);
      return;
    }
    spans.push_back({x0, x1});
  }
  void beginRows() {
    start.clear();
    spans.clear();
    start.push_back(0);
  }
  void endRow() { start.push_back(int32_t(spans.size())); }
};

// First span of [b, e) with x1 > x (spans sorted and disjoint).
const Span* firstEndingAfter(const Span* b, const Span* e, int32_t x) {
  return std::upper_bound(b, e, x, [](int32_t v, const Span& s) { return v < s.x1; });
}

// out += a \ b for one row.
void rowDifference(const Span* a, const Span* ae, const Span* b, const Span* be, Raster* out) {
  for (; a != ae; ++a) {
    int32_t x = a->x0;
    const Span* k = firstEndingAfter(b, be, x);
    for (; k != be && k->x0 < a->x1; ++k) {
      if (k->x0 > x) out->add(x, k->x0);
      x = std::max(x, k->x1);
      if (x >= a->x1) break;
    }
    if (x < a->x1) out->add(x, a->x1);
  }
}

// out += a ∩ b for one row.
void rowIntersection(const Span* a, const Span* ae, const Span* b, const Span* be, Raster* out) {
  while (a != ae && b != be) {
    const int32_t lo = std::max(a->x0, b->x0), hi = std::min(a->x1, b->x1);
    if (lo < hi) out->add(lo, hi);
    if (a->x1 < b->x1)
      ++a;
    else
      ++b;
  }
}

// Pixels of [x0, x1) covered by a row.
int64_t rowOverlap(const Span* b, const Span* be, int32_t x0, int32_t x1) {
  int64_t n = 0;
  for (const Span* k = firstEndingAfter(b, be, x0); k != be && k->x0 < x1; ++k)
    n += std::min(k->x1, x1) - std::max(k->x0, x0);
  return n;
}

// True when a row has a pixel in [x0 - 1, x1 + 1) (8-neighbourhood of a span).
bool rowTouches(const Span* b, const Span* be, int32_t x0, int32_t x1) {
  const Span* k = firstEndingAfter(b, be, x0 - 1);
  return k != be && k->x0 < x1 + 1;
}

// Unites the spans of a raster that are 8-connected; returns the union-find over span ids.
UnionFind connectSpans(const Raster& r) {
  UnionFind uf(r.spans.size());
  for (int y = 0; y + 1 < r.rows(); ++y) {
    const Span *a = r.begin(y), *ae = r.end(y), *b = r.begin(y + 1), *be = r.end(y + 1);
    while (a != ae && b != be) {
      if (a->x0 <= b->x1 && b->x0 <= a->x1)
        uf.unite(int32_t(a - r.spans.data()), int32_t(b - r.spans.data()));
      if (a->x1 < b->x1)
        ++a;
      else
        ++b;
    }
  }
  return uf;
}

// Pixel statistics of one region.
struct PixelRegion {
  int64_t pixels = 0;
  double sum_x = 0.0, sum_y = 0.0;  // sums of pixel indices
  int32_t min_x = std::numeric_limits<int32_t>::max(), min_y = min_x;
  int32_t max_x = std::numeric_limits<int32_t>::min(), max_y = max_x;
  void addSpan(int32_t y, const Span& s) {
    const int64_t n = s.x1 - s.x0;
    pixels += n;
    sum_x += 0.5 * double(s.x0 + s.x1 - 1) * double(n);
    sum_y += double(y) * double(n);
    min_x = std::min(min_x, s.x0);
    max_x = std::max(max_x, s.x1 - 1);
    min_y = std::min(min_y, y);
    max_y = std::max(max_y, y);
  }
};

// Defects of one kind in one layer, in pixels.
struct LayerAgg {
  size_t regions = 0;
  int64_t pixels = 0;
  PixelRegion largest;
  void add(const PixelRegion& r) {
    ++regions;
    pixels += r.pixels;
    if (r.pixels > largest.pixels) largest = r;
  }
};

// Adds every 8-connected region of a raster to agg.
void addRegions(const Raster& r, LayerAgg* agg) {
  if (r.spans.empty()) return;
  UnionFind uf = connectSpans(r);
  std::vector<int32_t> slot(r.spans.size(), -1);
  std::vector<PixelRegion> regions;
  for (int y = 0; y < r.rows(); ++y) {
    for (const Span* s = r.begin(y); s != r.end(y); ++s) {
      const int32_t root = uf.find(int32_t(s - r.spans.data()));
      if (slot[root] < 0) {
        slot[root] = int32_t(regions.size());
        regions.emplace_back();
      }
      regions[slot[root]].addSpan(y, *s);
    }
  }
  for (const auto& g : regions) agg->add(g);
}

struct LayerResult {
  LayerAgg islands_void, islands_external, overhang_void, overhang_external;
};

// ---------------------------------------------------------------------------------------
// Slicing.

struct Grid {
  double x0 = 0.0, y0 = 0.0, p = 1.0;
  int width = 0, height = 0;
  double yc(int j) const { return y0 + (double(j) + 0.5) * p; }
  // First pixel whose centre is >= x (clamped to [0, width]).
  int32_t column(double x) const {
    const double f = std::ceil((x - x0) / p - 0.5);
    if (f <= 0.0) return 0;
    if (f >= double(width)) return width;
    return int32_t(f);
  }
};

struct Crossing {
  int32_t row;
  double x;
  int8_t w;       // winding change moving in +x: +1 entering a CCW contour
  uint8_t outer;  // from an outer (non-void) shell
};

// Buffers reused from layer to layer within one task (capacity only, no state).
struct Scratch {
  std::vector<Crossing> cross, sorted;
  std::vector<int32_t> first, pos;
  Raster kept, cand_void, cand_ext, tmp, far;
};

class Slicer {
 public:
  Slicer(const TriMesh& mesh, const std::vector<uint8_t>& outer, const Grid& grid, double z_min,
         double layer, int layers)
      : mesh_(mesh), outer_(outer), grid_(grid), z_min_(z_min), layer_(layer), layers_(layers) {
    // Triangles crossing each layer plane: some vertex <= z and some vertex > z.
    std::vector<std::pair<int, int>> range(mesh.triangles.size(), {0, -1});
    std::vector<int32_t> count(size_t(layers) + 1, 0);
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const auto& tri = mesh.triangles[t];
      double lo = mesh.vertices[tri[0]].z(), hi = lo;
      for (int k = 1; k < 3; ++k) {
        lo = std::min(lo, mesh.vertices[tri[k]].z());
        hi = std::max(hi, mesh.vertices[tri[k]].z());
      }
      int n0 = std::max(0, int(std::floor((lo - z_min) / layer - 0.5)) - 1);
      while (n0 < layers && z(n0) < lo) ++n0;
      int n1 = n0;
      while (n1 < layers && z(n1) < hi) ++n1;
      range[t] = {n0, n1 - 1};
      for (int n = n0; n < n1; ++n) ++count[n + 1];
    }
    for (int n = 0; n < layers; ++n) count[n + 1] += count[n];
    start_ = count;
    tris_.resize(size_t(count[layers]));
    for (size_t t = 0; t < mesh.triangles.size(); ++t)
      for (int n = range[t].first; n <= range[t].second; ++n) tris_[count[n]++] = int32_t(t);
  }

  double z(int n) const { return z_min_ + (double(n) + 0.5) * layer_; }

  // Material (even-odd of all contours) and envelope (union of outer shells) of layer n.
  void slice(int n, Raster* material, Raster* envelope, Scratch* sc) const {
    const double zc = z(n);
    std::vector<Crossing>& cross = sc->cross;
    cross.clear();
    for (int32_t k = start_[n]; k < start_[n + 1]; ++k) {
      const int32_t t = tris_[k];
      const auto& tri = mesh_.triangles[t];
      bool above[3];
      for (int i = 0; i < 3; ++i) above[i] = mesh_.vertices[tri[i]].z() > zc;
      Eigen::Vector2d s(0, 0), e(0, 0);
      int found = 0;
      for (int i = 0; i < 3; ++i) {
        const int j = (i + 1) % 3;
        if (above[i] == above[j]) continue;
        const Eigen::Vector2d q = edgePoint(tri[i], tri[j], zc);
        if (above[i])
          s = q;
        else
          e = q;  // contour runs from the down-edge to the up-edge
        ++found;
      }
      if (found != 2) continue;
      const double ylo = std::min(s.y(), e.y()), yhi = std::max(s.y(), e.y());
      if (!(ylo < yhi)) continue;
      int j = std::max(0, int(std::floor((ylo - grid_.y0) / grid_.p - 0.5)) - 1);
      for (; j < grid_.height; ++j) {
        const double y = grid_.yc(j);
        if (y >= yhi) break;
        if (y < ylo) continue;
        const double x = s.x() + (y - s.y()) * (e.x() - s.x()) / (e.y() - s.y());
        cross.push_back({int32_t(j), x, int8_t(e.y() < s.y() ? 1 : -1), outer_[t]});
      }
    }
    // Counting sort by row, then by x within each row.
    std::vector<int32_t>& first = sc->first;
    first.assign(size_t(grid_.height) + 1, 0);
    for (const auto& c : cross) ++first[size_t(c.row) + 1];
    for (int j = 0; j < grid_.height; ++j) first[j + 1] += first[j];
    std::vector<Crossing>& sorted = sc->sorted;
    sorted.resize(cross.size());
    sc->pos.assign(first.begin(), first.end() - 1);
    for (const auto& c : cross) sorted[size_t(sc->pos[c.row]++)] = c;
    material->beginRows();
    envelope->beginRows();
    for (int j = 0; j < grid_.height; ++j) {
      const auto rb = sorted.begin() + first[j], re = sorted.begin() + first[j + 1];
      std::sort(rb, re, [](const Crossing& a, const Crossing& b) {
        if (a.x != b.x) return a.x < b.x;
        return a.w > b.w;
      });
      const size_t k = size_t(first[j]), e = size_t(first[j + 1]);
      // Even-odd fill of everything.
      for (size_t i = k; i + 1 < e; i += 2)
        material->add(grid_.column(sorted[i].x), grid_.column(sorted[i + 1].x));
      // Nonzero winding of the outer shells.
      int w = 0;
      double xa = 0.0;
      for (size_t i = k; i < e; ++i) {
        if (!sorted[i].outer) continue;
        const int w2 = w + sorted[i].w;
        if (w <= 0 && w2 > 0) xa = sorted[i].x;
        if (w > 0 && w2 <= 0) envelope->add(grid_.column(xa), grid_.column(sorted[i].x));
        w = w2;
      }
      material->endRow();
      envelope->endRow();
    }
  }

 private:
  // Crossing of edge (a, b) with the plane z, computed in a canonical vertex order so that
  // the two triangles sharing the edge produce bit-identical points.
  Eigen::Vector2d edgePoint(int32_t a, int32_t b, double zc) const {
    if (a > b) std::swap(a, b);
    const Eigen::Vector3d& pa = mesh_.vertices[a];
    const Eigen::Vector3d& pb = mesh_.vertices[b];
    const double t = (zc - pa.z()) / (pb.z() - pa.z());
    return Eigen::Vector2d(pa.x() + t * (pb.x() - pa.x()), pa.y() + t * (pb.y() - pa.y()));
  }

  const TriMesh& mesh_;
  const std::vector<uint8_t>& outer_;
  Grid grid_;
  double z_min_, layer_;
  int layers_;
  std::vector<int32_t> start_, tris_;
};

// ---------------------------------------------------------------------------------------
// Comparing layer n with layer n-1.

struct Analyzer {
  int height;
  double limit_px;  // allowed distance to the material below, pixels
  int radius;       // floor(limit_px)

  // Marks pixels of `cand` farther than limit_px from every pixel of `below` (exact
  // Euclidean distance between pixel centres). For each row of `below` within the limit, a
  // span [x0, x1) of `below` covers the candidates in [x0 - w, x1 + w) with
  // w^2 + dy^2 <= limit^2.
  void farPixels(const Raster& cand, const Raster& below, Raster* out) const {
    const double limit2 = limit_px * limit_px;
    std::vector<uint8_t> near;
    out->beginRows();
    for (int y = 0; y < height; ++y) {
      for (const Span* c = cand.begin(y); c != cand.end(y); ++c) {
        const int32_t a = c->x0, b = c->x1;
        near.assign(size_t(b - a), 0);
        int64_t pending = b - a;
        for (int step = 0; step <= 2 * radius && pending > 0; ++step) {
          const int dy = (step + 1) / 2 * ((step & 1) ? 1 : -1);
          const int r = y + dy;
          if (r < 0 || r >= height || below.rowEmpty(r)) continue;
          const double rest = limit2 - double(dy) * double(dy);
          if (rest < 0.0) continue;
          int32_t w = int32_t(std::floor(std::sqrt(rest)));
          while (double(w + 1) * double(w + 1) <= rest) ++w;
          while (w > 0 && double(w) * double(w) > rest) --w;
          const Span* se = below.end(r);
          for (const Span* s = firstEndingAfter(below.begin(r), se, a - w); s != se; ++s) {
            if (s->x0 - w >= b) break;
            const int32_t lo = std::max(a, s->x0 - w), hi = std::min(b, s->x1 + w);
            for (int32_t x = lo; x < hi; ++x) {
              uint8_t& n = near[size_t(x - a)];
              pending -= 1 - n;
              n = 1;
            }
          }
        }
        if (pending == 0) continue;
        int32_t run = -1;
        for (int32_t x = a; x <= b; ++x) {
          const bool far = x < b && !near[size_t(x - a)];
          if (far && run < 0) run = x;
          if (!far && run >= 0) {
            out->add(run, x);
            run = -1;
          }
        }
      }
      out->endRow();
    }
  }

  LayerResult compare(const Raster& prev, const Raster& prev_env, const Raster& cur,
                      Scratch* sc) const {
    LayerResult res;
    // Islands: 8-connected components of cur touching no pixel of prev (8-neighbourhood).
    UnionFind uf = connectSpans(cur);
    const size_t ns = cur.spans.size();
    std::vector<uint8_t> touches(ns, 0);
    std::vector<int64_t> env_pixels(ns, 0);
    for (int y = 0; y < height; ++y) {
      for (const Span* s = cur.begin(y); s != cur.end(y); ++s) {
        const int32_t id = uf.find(int32_t(s - cur.spans.data()));
        for (int r = std::max(0, y - 1); r <= std::min(height - 1, y + 1); ++r)
          if (!touches[id] && rowTouches(prev.begin(r), prev.end(r), s->x0, s->x1)) touches[id] = 1;
        env_pixels[id] += rowOverlap(prev_env.begin(y), prev_env.end(y), s->x0, s->x1);
      }
    }
    std::vector<int32_t> slot(ns, -1);
    std::vector<PixelRegion> islands;
    std::vector<uint8_t> island_void;
    Raster& kept = sc->kept;  // cur without its island spans
    kept.beginRows();
    for (int y = 0; y < height; ++y) {
      for (const Span* s = cur.begin(y); s != cur.end(y); ++s) {
        const int32_t id = uf.find(int32_t(s - cur.spans.data()));
        if (touches[id]) {
          kept.add(s->x0, s->x1);
          continue;
        }
        if (slot[id] < 0) {
          slot[id] = int32_t(islands.size());
          islands.emplace_back();
          island_void.push_back(env_pixels[id] > 0);
        }
        islands[slot[id]].addSpan(y, *s);
      }
      kept.endRow();
    }
    for (size_t i = 0; i < islands.size(); ++i)
      (island_void[i] ? res.islands_void : res.islands_external).add(islands[i]);

    // Overhang: new material (not in prev), split by the envelope below.
    Raster &cand_void = sc->cand_void, &cand_ext = sc->cand_ext, &tmp = sc->tmp;
    cand_void.beginRows();
    cand_ext.beginRows();
    for (int y = 0; y < height; ++y) {
      tmp.beginRows();
      rowDifference(kept.begin(y), kept.end(y), prev.begin(y), prev.end(y), &tmp);
      tmp.endRow();
      rowIntersection(tmp.begin(0), tmp.end(0), prev_env.begin(y), prev_env.end(y), &cand_void);
      rowDifference(tmp.begin(0), tmp.end(0), prev_env.begin(y), prev_env.end(y), &cand_ext);
      cand_void.endRow();
      cand_ext.endRow();
    }
    Raster& far = sc->far;
    if (!cand_void.spans.empty()) {
      farPixels(cand_void, prev, &far);
      addRegions(far, &res.overhang_void);
    }
    if (!cand_ext.spans.empty()) {
      farPixels(cand_ext, prev, &far);
      addRegions(far, &res.overhang_external);
    }
    return res;
  }
};

DefectRegion toRegion(const PixelRegion& r, const Grid& g) {
  DefectRegion d;
  if (r.pixels <= 0) return d;
  const double p = g.p;
  d.area_mm2 = double(r.pixels) * p * p;
  d.centroid_mm = {g.x0 + (r.sum_x / double(r.pixels) + 0.5) * p,
                   g.y0 + (r.sum_y / double(r.pixels) + 0.5) * p};
  d.lo_mm = {g.x0 + r.min_x * p, g.y0 + r.min_y * p};
  d.hi_mm = {g.x0 + (r.max_x + 1) * p, g.y0 + (r.max_y + 1) * p};
  return d;
}

DefectStats reduce(const std::vector<LayerResult>& layers, LayerAgg LayerResult::*member,
                   const Grid& g, const Slicer& slicer, int worst) {
  DefectStats st;
  std::vector<int> order;
  int64_t pixels = 0;
  for (int n = 0; n < int(layers.size()); ++n) {
    const LayerAgg& a = layers[n].*member;
    if (a.regions == 0) continue;
    st.regions += a.regions;
    ++st.layers;
    pixels += a.pixels;
    order.push_back(n);
  }
  st.area_mm2 = double(pixels) * g.p * g.p;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return (layers[a].*member).pixels > (layers[b].*member).pixels;
  });
  if (int(order.size()) > worst) order.resize(size_t(worst));
  for (int n : order) {
    const LayerAgg& a = layers[n].*member;
    LayerDefects d;
    d.layer = n;
    d.z_mm = slicer.z(n);
    d.regions = a.regions;
    d.area_mm2 = double(a.pixels) * g.p * g.p;
    d.largest = toRegion(a.largest, g);
    st.worst.push_back(d);
  }
  return st;
}

// ---------------------------------------------------------------------------------------
// Formatting.

nlohmann::json vec(const Eigen::Vector2d& v) { return nlohmann::json::array({v.x(), v.y()}); }
nlohmann::json vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}
nlohmann::json mat(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back(vec(Eigen::Vector3d(m.row(r).transpose())));
  return j;
}

nlohmann::json defectsJson(const DefectStats& s) {
  nlohmann::json j;
  j["regions"] = s.regions;
  j["layers"] = s.layers;
  j["area_mm2"] = s.area_mm2;
  nlohmann::json w = nlohmann::json::array();
  for (const auto& d : s.worst) {
    w.push_back({{"layer", d.layer},
                 {"z_mm", d.z_mm},
                 {"regions", d.regions},
                 {"area_mm2", d.area_mm2},
                 {"largest",
                  {{"area_mm2", d.largest.area_mm2},
                   {"centroid_mm", vec(d.largest.centroid_mm)},
                   {"bbox_lo_mm", vec(d.largest.lo_mm)},
                   {"bbox_hi_mm", vec(d.largest.hi_mm)}}}});
  }
  j["worst_layers"] = w;
  return j;
}

std::string fmt(const char* f, ...) __attribute__((format(printf, 1, 2)));
std::string fmt(const char* f, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, f);
  std::vsnprintf(buf, sizeof buf, f, ap);
  va_end(ap);
  return buf;
}

std::string defectLine(const char* name, const DefectStats& s) {
  std::string out =
      fmt("  %-28s %zu regions in %zu layers, %.4g mm^2", name, s.regions, s.layers, s.area_mm2);
  if (!s.worst.empty()) {
    const auto& w = s.worst[0];
    out += fmt("; worst layer %d (z %.3f mm): %.4g mm^2 at (%.2f, %.2f)", w.layer, w.z_mm,
               w.area_mm2, w.largest.centroid_mm.x(), w.largest.centroid_mm.y());
  }
  return out + "\n";
}

std::string defectFailure(const char* name, const DefectStats& s) {
  std::string out =
      fmt("%s: %zu regions in %zu layers (%.4g mm^2)", name, s.regions, s.layers, s.area_mm2);
  if (!s.worst.empty()) {
    const auto& w = s.worst[0];
    out += fmt(", worst layer %d at z %.3f mm, xy (%.2f, %.2f)", w.layer, w.z_mm,
               w.largest.centroid_mm.x(), w.largest.centroid_mm.y());
  }
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------

VerifyReport verifyMesh(const TriMesh& input, const VerifyOptions& options) {
  std::string err;
  if (!options.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  if (input.triangles.empty()) throwError(ErrorCode::kBadInput, "mesh has no triangles");
  for (const auto& v : input.vertices)
    if (!v.allFinite()) throwError(ErrorCode::kBadInput, "mesh has NaN or infinite coordinates");
  for (const auto& t : input.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || size_t(t[k]) >= input.vertices.size())
        throwError(ErrorCode::kBadInput, "mesh has a triangle with an invalid vertex index");

  VerifyReport rep;
  rep.options = options;
  const TriMesh mesh = weldVertices(input, 0.0);
  if (mesh.triangles.empty()) throwError(ErrorCode::kBadInput, "mesh has no valid triangles");

  // 1. Topology.
  const MeshTopology topo = analyzeTopology(mesh);
  VerifyTopology& T = rep.topology;
  T.vertices = mesh.vertices.size();
  T.triangles = mesh.triangles.size();
  T.boundary_edges = topo.boundary_edges;
  T.nonmanifold_edges = topo.nonmanifold_edges;
  T.misoriented_edges = topo.misoriented_edges;
  T.degenerate_triangles = topo.degenerate_triangles;
  T.closed = topo.closed();
  T.oriented = topo.oriented();
  std::vector<uint8_t> outer(mesh.triangles.size(), 1);
  for (const auto& s : topo.shells) {
    T.shells.push_back({s.triangles.size(), s.signed_volume_mm3, s.is_void});
    if (s.is_void) {
      ++T.void_shells;
      for (int32_t t : s.triangles)
        if (t >= 0 && size_t(t) < outer.size()) outer[t] = 0;
    }
  }
  if (!T.closed)
    rep.failures.push_back(fmt("mesh is not closed: %zu boundary edges, %zu non-manifold edges",
                               T.boundary_edges, T.nonmanifold_edges));
  if (!T.oriented)
    rep.failures.push_back(
        fmt("mesh is not consistently oriented: %zu edges used twice in the same direction",
            T.misoriented_edges));

  // 2. Mass properties.
  const Moments m = meshMoments(mesh);
  VerifyMass& M = rep.mass;
  M.volume_mm3 = m.v;
  if (m.v > 0.0) {
    M.centre_of_mass = m.centreOfMass();
    M.inertia = m.inertia();
    const Principal pr = principal(M.inertia);
    M.principal_moments = pr.moments;
    M.principal_axes = pr.axes;
  } else {
    rep.failures.push_back(fmt("enclosed volume is not positive (%.6g mm^3)", m.v));
  }

  // 3. Printability.
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  mesh.bounds(&lo, &hi);
  VerifyPrint& P = rep.print;
  const double p = options.pixel_mm, L = options.layer_mm;
  P.z_min_mm = lo.z();
  P.z_max_mm = hi.z();
  P.overhang_limit_mm = L * std::tan(options.max_overhang_deg * M_PI / 180.0) + p;
  const double nl = std::ceil((hi.z() - lo.z()) / L - 1e-9);
  const double wx = std::ceil((hi.x() - lo.x()) / p) + 4, wy = std::ceil((hi.y() - lo.y()) / p) + 4;
  if (nl > 1e6 || wx > 2e5 || wy > 2e5)
    throwError(ErrorCode::kBadInput,
               fmt("model too large for the raster: %.0f layers, %.0f x %.0f pixels "
                   "(increase --layer or --pixel)",
                   nl, wx, wy));
  P.layers = std::max(1, int(nl));
  Grid g;
  g.p = p;
  g.x0 = lo.x() - 2 * p;
  g.y0 = lo.y() - 2 * p;
  g.width = int(wx);
  g.height = int(wy);
  P.grid_origin_mm = {g.x0, g.y0};
  P.grid_width = g.width;
  P.grid_height = g.height;
  const Slicer slicer(mesh, outer, g, lo.z(), L, P.layers);
  Analyzer an;
  an.height = g.height;
  an.limit_px = P.overhang_limit_mm / p;
  an.radius = int(std::floor(an.limit_px));
  std::vector<LayerResult> results(size_t(P.layers));
  if (P.layers > 1) {
    tbb::parallel_for(
        tbb::blocked_range<int>(1, P.layers, 16),
        [&](const tbb::blocked_range<int>& r) {
          Raster prev, prev_env, cur, cur_env;
          Scratch sc;
          slicer.slice(r.begin() - 1, &prev, &prev_env, &sc);
          for (int n = r.begin(); n != r.end(); ++n) {
            slicer.slice(n, &cur, &cur_env, &sc);
            results[size_t(n)] = an.compare(prev, prev_env, cur, &sc);
            std::swap(prev, cur);
            std::swap(prev_env, cur_env);
          }
        },
        tbb::simple_partitioner());
  }
  const int worst = options.worst_layers;
  P.islands_void = reduce(results, &LayerResult::islands_void, g, slicer, worst);
  P.overhang_void = reduce(results, &LayerResult::overhang_void, g, slicer, worst);
  P.islands_external = reduce(results, &LayerResult::islands_external, g, slicer, worst);
  P.overhang_external = reduce(results, &LayerResult::overhang_external, g, slicer, worst);
  if (P.islands_void.regions > 0)
    rep.failures.push_back(defectFailure("islands over voids", P.islands_void));
  if (P.overhang_void.regions > 0)
    rep.failures.push_back(defectFailure("overhang over voids", P.overhang_void));

  // 4. Standing and spinning.
  ContactOptions co;
  co.eps_mm = options.contact_eps_mm;
  if (options.stand || options.spin) {
    const ContactRegion cr = contactRegion(mesh, co);
    const Eigen::Vector2d com_xy = M.centre_of_mass.head<2>();
    if (options.stand) {
      rep.has_stand = true;
      VerifyStand& S = rep.stand;
      S.ground_z_mm = cr.ground_z;
      S.support_polygon = cr.hull;
      S.support_area_mm2 = cr.area_mm2;
      S.contact_centre_mm = cr.centroid;
      S.com_xy_mm = com_xy;
      S.margin_mm = signedMargin(cr.hull, com_xy);
      S.stands = m.v > 0.0 && S.margin_mm > 0.0;
      if (!S.stands)
        rep.failures.push_back(
            fmt("centre of mass (%.3f, %.3f) is outside the support polygon (margin %.3f mm)",
                com_xy.x(), com_xy.y(), S.margin_mm));
    }
    if (options.spin) {
      rep.has_spin = true;
      VerifySpin& W = rep.spin;
      W.pointed = cr.pointed();
      if (W.pointed) {
        // The lowest point (mean of the vertices at the lowest z).
        Eigen::Vector2d sum(0, 0);
        int n = 0;
        for (const auto& v : mesh.vertices)
          if (v.z() == cr.ground_z) {
            sum += v.head<2>();
            ++n;
          }
        W.spin_point_mm = n > 0 ? Eigen::Vector2d(sum / n) : cr.centroid;
      } else {
        W.spin_point_mm = cr.centroid;
      }
      const Eigen::Matrix3d& I = M.inertia;
      const Eigen::Vector3d axis = M.principal_axes.col(2);
      W.axis_angle_deg = std::acos(std::min(1.0, std::abs(axis.z()))) * 180.0 / M_PI;
      W.com_offset_mm = (com_xy - W.spin_point_mm).norm();
      const double i33 = I(2, 2);
      if (i33 > 0.0) {
        W.e_spin = (I(0, 0) * I(0, 0) + I(1, 1) * I(1, 1) + 2.0 * I(0, 1) * I(0, 1)) / (i33 * i33);
        W.e_axis = (I(0, 2) * I(0, 2) + I(1, 2) * I(1, 2)) / (i33 * i33);
      }
      if (options.max_spin_energy > 0.0 && !(W.e_spin <= options.max_spin_energy))
        rep.failures.push_back(
            fmt("spin energy %.4f exceeds %.4f", W.e_spin, options.max_spin_energy));
      if (options.max_axis_angle_deg > 0.0 && !(W.axis_angle_deg <= options.max_axis_angle_deg))
        rep.failures.push_back(fmt("largest principal axis is %.3f deg from z (limit %.3f)",
                                   W.axis_angle_deg, options.max_axis_angle_deg));
    }
  }
  return rep;
}

nlohmann::json VerifyReport::toJson() const {
  nlohmann::json j;
  j["passed"] = passed();
  j["failures"] = failures;
  j["options"] = {{"layer_mm", options.layer_mm},
                  {"max_overhang_deg", options.max_overhang_deg},
                  {"pixel_mm", options.pixel_mm},
                  {"stand", options.stand},
                  {"spin", options.spin},
                  {"contact_eps_mm", options.contact_eps_mm},
                  {"max_spin_energy", options.max_spin_energy},
                  {"max_axis_angle_deg", options.max_axis_angle_deg}};
  nlohmann::json shells = nlohmann::json::array();
  for (const auto& s : topology.shells)
    shells.push_back({{"triangles", s.triangles},
                      {"signed_volume_mm3", s.signed_volume_mm3},
                      {"is_void", s.is_void}});
  j["topology"] = {{"vertices", topology.vertices},
                   {"triangles", topology.triangles},
                   {"closed", topology.closed},
                   {"oriented", topology.oriented},
                   {"boundary_edges", topology.boundary_edges},
                   {"nonmanifold_edges", topology.nonmanifold_edges},
                   {"misoriented_edges", topology.misoriented_edges},
                   {"degenerate_triangles", topology.degenerate_triangles},
                   {"shells", topology.shells.size()},
                   {"void_shells", topology.void_shells},
                   {"shell_list", shells}};
  j["mass"] = {{"volume_mm3", mass.volume_mm3},
               {"centre_of_mass_mm", vec(mass.centre_of_mass)},
               {"inertia_mm5", mat(mass.inertia)},
               {"principal_moments_mm5", vec(mass.principal_moments)},
               {"principal_axes_columns", mat(mass.principal_axes)}};
  j["print"] = {{"layers", print.layers},
                {"z_min_mm", print.z_min_mm},
                {"z_max_mm", print.z_max_mm},
                {"grid_origin_mm", vec(print.grid_origin_mm)},
                {"grid_pixels", {print.grid_width, print.grid_height}},
                {"overhang_limit_mm", print.overhang_limit_mm},
                {"islands_over_voids", defectsJson(print.islands_void)},
                {"overhang_over_voids", defectsJson(print.overhang_void)},
                {"islands_external", defectsJson(print.islands_external)},
                {"overhang_external", defectsJson(print.overhang_external)}};
  if (has_stand) {
    nlohmann::json poly = nlohmann::json::array();
    for (const auto& q : stand.support_polygon) poly.push_back(vec(q));
    j["stand"] = {{"ground_z_mm", stand.ground_z_mm},
                  {"support_polygon_mm", poly},
                  {"support_area_mm2", stand.support_area_mm2},
                  {"contact_centre_mm", vec(stand.contact_centre_mm)},
                  {"com_xy_mm", vec(stand.com_xy_mm)},
                  {"margin_mm", stand.margin_mm},
                  {"stands", stand.stands}};
  }
  if (has_spin) {
    j["spin"] = {{"pointed_bottom", spin.pointed},
                 {"spin_point_mm", vec(spin.spin_point_mm)},
                 {"axis_angle_deg", spin.axis_angle_deg},
                 {"com_offset_mm", spin.com_offset_mm},
                 {"e_spin", spin.e_spin},
                 {"e_axis", spin.e_axis}};
  }
  return j;
}

std::string VerifyReport::summary() const {
  std::string s;
  s += fmt("topology: %zu vertices, %zu triangles, %zu shells (%zu voids); %s, %s\n",
           topology.vertices, topology.triangles, topology.shells.size(), topology.void_shells,
           topology.closed ? "closed" : "NOT closed",
           topology.oriented ? "oriented" : "NOT oriented");
  if (!topology.closed || !topology.oriented)
    s += fmt("  boundary edges %zu, non-manifold edges %zu, misoriented edges %zu\n",
             topology.boundary_edges, topology.nonmanifold_edges, topology.misoriented_edges);
  const auto& c = mass.centre_of_mass;
  s += fmt("mass: volume %.6g mm^3, centre of mass (%.4f, %.4f, %.4f) mm\n", mass.volume_mm3, c.x(),
           c.y(), c.z());
  s += fmt("  principal moments %.6g %.6g %.6g mm^5 (unit density)\n", mass.principal_moments(0),
           mass.principal_moments(1), mass.principal_moments(2));
  s +=
      fmt("print: %d layers of %.3g mm, z %.3f..%.3f mm, %d x %d pixels of %.3g mm, "
          "overhang limit %.3f mm per layer\n",
          print.layers, options.layer_mm, print.z_min_mm, print.z_max_mm, print.grid_width,
          print.grid_height, options.pixel_mm, print.overhang_limit_mm);
  s += defectLine("islands over voids:", print.islands_void);
  s += defectLine("overhang over voids:", print.overhang_void);
  s += defectLine("islands outside (info):", print.islands_external);
  s += defectLine("outer overhang (info):", print.overhang_external);
  if (has_stand)
    s += fmt("stand: support polygon %zu points, %.4g mm^2; com (%.3f, %.3f), margin %.3f mm: %s\n",
             stand.support_polygon.size(), stand.support_area_mm2, stand.com_xy_mm.x(),
             stand.com_xy_mm.y(), stand.margin_mm, stand.stands ? "stands" : "FALLS");
  if (has_spin)
    s +=
        fmt("spin: spin point (%.3f, %.3f)%s, axis %.3f deg from z, com offset %.4f mm, "
            "E_spin %.5f, E_axis %.3g\n",
            spin.spin_point_mm.x(), spin.spin_point_mm.y(), spin.pointed ? " (pointed)" : "",
            spin.axis_angle_deg, spin.com_offset_mm, spin.e_spin, spin.e_axis);
  if (passed()) {
    s += "PASS\n";
  } else {
    s += "FAIL\n";
    for (const auto& f : failures) s += "  - " + f + "\n";
  }
  return s;
}

}  // namespace sfcarve
