#include "sfcarve/check/slicer.h"

#include <algorithm>
#include <utility>

namespace sfcarve {

MeshSlicer::MeshSlicer(const TriMesh& mesh, const std::vector<uint8_t>& outer,
                       const PixelGrid& grid, double z_min_mm, double layer_mm, int layers)
    : mesh_(mesh), outer_(outer), grid_(grid), z_min_(z_min_mm), layer_(layer_mm), layers_(layers) {
  // The layers that cut each triangle: lowest vertex <= z(n) < highest vertex.
  std::vector<std::pair<int, int>> range(mesh.triangles.size(), {0, -1});
  std::vector<int32_t> count(size_t(layers) + 1, 0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    double lo = mesh.vertices[tri[0]].z(), hi = lo;
    for (int k = 1; k < 3; ++k) {
      lo = std::min(lo, mesh.vertices[tri[k]].z());
      hi = std::max(hi, mesh.vertices[tri[k]].z());
    }
    // Start below the first candidate and walk up.
    int n0 = std::max(0, int(std::floor((lo - z_min_mm) / layer_mm - 0.5)) - 1);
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

Eigen::Vector2d MeshSlicer::edgePoint(int32_t a, int32_t b, double zc) const {
  if (a > b) std::swap(a, b);
  const Eigen::Vector3d& pa = mesh_.vertices[a];
  const Eigen::Vector3d& pb = mesh_.vertices[b];
  const double t = (zc - pa.z()) / (pb.z() - pa.z());
  return Eigen::Vector2d(pa.x() + t * (pb.x() - pa.x()), pa.y() + t * (pb.y() - pa.y()));
}

void MeshSlicer::slice(int n, SpanRaster* material, SpanRaster* envelope, SliceScratch* sc) const {
  using Crossing = SliceScratch::Crossing;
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
      // The contour segment runs from the edge that goes down through the plane (s) to the
      // edge that goes up (e); counter-clockwise around an outward-facing solid.
      if (above[i])
        s = q;
      else
        e = q;
      ++found;
    }
    if (found != 2) continue;
    // Crossings with the row centre lines y in [ylo, yhi): half-open, so a contour vertex on
    // a centre line gives one crossing where the contour passes through it, and zero or two
    // where it turns back.
    const double ylo = std::min(s.y(), e.y()), yhi = std::max(s.y(), e.y());
    if (!(ylo < yhi)) continue;
    int j = std::max(0, int(std::floor((ylo - grid_.y0_mm) / grid_.pixel_mm - 0.5)) - 1);
    for (; j < grid_.height; ++j) {
      const double y = grid_.yc(j);
      if (y >= yhi) break;
      if (y < ylo) continue;
      const double x = s.x() + (y - s.y()) * (e.x() - s.x()) / (e.y() - s.y());
      cross.push_back({int32_t(j), x, int8_t(e.y() < s.y() ? 1 : -1), outer_[t]});
    }
  }
  // Counting sort by row, then by x within each row (entering before leaving at equal x).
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
    // Positive winding of the outer shells.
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

}  // namespace sfcarve
