// Meshes built in code for tests (closed, outward oriented, world mm).
#pragma once
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <utility>

#include "sfcarve/core/mesh.h"

namespace sfcarve::testing {

inline TriMesh makeBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriMesh m;
  for (int c = 0; c < 8; ++c)
    m.vertices.emplace_back(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(), c & 4 ? hi.z() : lo.z());
  const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& q : f) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// Icosphere of radius r (vertices on the sphere), `subdiv` loop subdivisions.
inline TriMesh makeIcosphere(double r, int subdiv, const Eigen::Vector3d& c = Eigen::Vector3d::Zero()) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriMesh m;
  const double v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                           {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) m.vertices.push_back(Eigen::Vector3d(p[0], p[1], p[2]).normalized());
  m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int s = 0; s < subdiv; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      return mid[key] = int(m.vertices.size() - 1);
    };
    std::vector<std::array<int32_t, 3>> out;
    for (auto& f : m.triangles) {
      int a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), d = midpoint(f[2], f[0]);
      out.push_back({f[0], a, d});
      out.push_back({f[1], b, a});
      out.push_back({f[2], d, b});
      out.push_back({a, b, d});
    }
    m.triangles = out;
  }
  for (auto& p : m.vertices) p = c + r * p;
  return m;
}

// Writes a leaning parallelepiped as OBJ to `path`: base [0,20]^2 mm at z = 0, the top face
// shifted by `shift` mm in x at height h mm (quads split in two triangles).
inline void writeLeaningBlockObj(const std::filesystem::path& path, double shift, double h) {
  std::ofstream f(path);
  for (int c = 0; c < 8; ++c) {
    const double x = (c & 1 ? 20.0 : 0.0) + (c & 4 ? shift : 0.0);
    f << "v " << x << " " << (c & 2 ? 20.0 : 0.0) << " " << (c & 4 ? h : 0.0) << "\n";
  }
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& a : q) {
    f << "f " << a[0] + 1 << " " << a[1] + 1 << " " << a[2] + 1 << "\n";
    f << "f " << a[0] + 1 << " " << a[2] + 1 << " " << a[3] + 1 << "\n";
  }
}

}  // namespace sfcarve::testing
