// A reference for tests, independent of the code under test: the volume and centre of mass
// of the union of closed meshes by integration over vertical lines.
#pragma once
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "sfcarve/core/mesh.h"

namespace sfcarve::testing {

// Volume and centre of mass of the union of closed meshes by integration over vertical lines
// on a grid of `step` mm: per line, the crossings of each mesh's triangles sorted in z and
// paired (parity), the intervals of all meshes united.
struct ColumnFigures {
  double volume = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
};
inline ColumnFigures columnUnion(const std::vector<const TriMesh*>& meshes, double step) {
  Eigen::Vector3d lo(1e30, 1e30, 1e30), hi(-1e30, -1e30, -1e30);
  for (const TriMesh* m : meshes) {
    Eigen::Vector3d a, b;
    m->bounds(&a, &b);
    lo = lo.cwiseMin(a);
    hi = hi.cwiseMax(b);
  }
  const int nx = int(std::ceil((hi.x() - lo.x()) / step)) + 1;
  const int ny = int(std::ceil((hi.y() - lo.y()) / step)) + 1;
  // Triangles binned by the columns their xy box covers.
  std::vector<std::vector<std::pair<int, int>>> bins(size_t(nx) * size_t(ny));
  for (int mi = 0; mi < int(meshes.size()); ++mi) {
    const TriMesh& m = *meshes[size_t(mi)];
    for (int t = 0; t < int(m.triangles.size()); ++t) {
      Eigen::Vector2d a(1e30, 1e30), b(-1e30, -1e30);
      for (int k = 0; k < 3; ++k) {
        const auto& p = m.vertices[size_t(m.triangles[size_t(t)][size_t(k)])];
        a = a.cwiseMin(p.head<2>());
        b = b.cwiseMax(p.head<2>());
      }
      for (int i = std::max(0, int((a.x() - lo.x()) / step) - 1);
           i <= std::min(nx - 1, int((b.x() - lo.x()) / step) + 1); ++i)
        for (int j = std::max(0, int((a.y() - lo.y()) / step) - 1);
             j <= std::min(ny - 1, int((b.y() - lo.y()) / step) + 1); ++j)
          bins[size_t(i) * size_t(ny) + size_t(j)].push_back({mi, t});
    }
  }
  ColumnFigures f;
  const double jitter = 0.123456789 * step;  // lines off the lattice of the generated meshes
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const double x = lo.x() + i * step + jitter, y = lo.y() + j * step + 0.5 * jitter;
      std::vector<std::pair<double, double>> spans;
      std::vector<std::vector<double>> z(meshes.size());
      for (const auto& [mi, t] : bins[size_t(i) * size_t(ny) + size_t(j)]) {
        const TriMesh& m = *meshes[size_t(mi)];
        const auto& tri = m.triangles[size_t(t)];
        const Eigen::Vector3d& a = m.vertices[size_t(tri[0])];
        const Eigen::Vector3d& b = m.vertices[size_t(tri[1])];
        const Eigen::Vector3d& c = m.vertices[size_t(tri[2])];
        const double d = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
        if (d == 0) continue;
        const double u = ((b.x() - x) * (c.y() - y) - (c.x() - x) * (b.y() - y)) / d;
        const double v = ((c.x() - x) * (a.y() - y) - (a.x() - x) * (c.y() - y)) / d;
        const double w = 1 - u - v;
        if (u < 0 || v < 0 || w < 0) continue;
        z[size_t(mi)].push_back(u * a.z() + v * b.z() + w * c.z());
      }
      for (auto& zs : z) {
        std::sort(zs.begin(), zs.end());
        for (size_t k = 0; k + 1 < zs.size(); k += 2) spans.push_back({zs[k], zs[k + 1]});
      }
      std::sort(spans.begin(), spans.end());
      double top = -1e30;
      for (const auto& [z0, z1] : spans) {
        const double s = std::max(z0, top);
        if (z1 > s) {
          const double len = z1 - s;
          f.volume += len;
          f.com += len * Eigen::Vector3d(x, y, 0.5 * (s + z1));
          top = z1;
        }
      }
    }
  f.com /= f.volume;
  f.volume *= step * step;
  return f;
}

}  // namespace sfcarve::testing
