// Meshes built in code for tests (closed, outward oriented, world mm).
#pragma once
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <utility>
#include <vector>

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

// A scan-like lumpy blob, closed and outward oriented: an icosphere subdivided `subdiv` times,
// radius 20 mm with lumps of up to 13 %, stretched 1.3x in x and 0.8x in z; its underside
// (z < 0) is flattened by `underside` (1 = as round as the top).
inline TriMesh makeLumpyBlob(int subdiv, double underside = 1.0) {
  TriMesh m = makeIcosphere(1.0, subdiv);
  for (auto& p : m.vertices) {
    const double r = 20 * (1 + 0.08 * std::sin(3 * p.x() + 1) * std::cos(2 * p.y()) +
                           0.05 * std::sin(5 * p.z()));
    const double z = 0.8 * r * p.z();
    p = Eigen::Vector3d(1.3 * r * p.x(), r * p.y(), z < 0 ? underside * z : z);
  }
  return m;
}

// The defects of a range scan on a closed mesh: the triangles whose three points satisfy
// `opened` removed (the part the scanner did not see), about one in `missing_one_in` of the
// others removed at random (small holes), and `flaps` stray triangles standing on edges of
// the surface (one non-manifold edge each). Deterministic for a seed.
template <typename Opened>
TriMesh withScanDefects(const TriMesh& m, Opened opened, unsigned missing_one_in, int flaps,
                        unsigned seed) {
  TriMesh out;
  out.vertices = m.vertices;
  uint64_t state = seed * 6364136223846793005ull + 1442695040888963407ull;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return unsigned(state >> 33);
  };
  for (const auto& t : m.triangles) {
    const bool seen = !(opened(m.vertices[size_t(t[0])]) && opened(m.vertices[size_t(t[1])]) &&
                        opened(m.vertices[size_t(t[2])]));
    if (seen && next() % missing_one_in != 0) out.triangles.push_back(t);
  }
  for (int k = 0; k < flaps; ++k) {
    const auto t = out.triangles[next() % out.triangles.size()];
    const Eigen::Vector3d& a = out.vertices[size_t(t[0])];
    const Eigen::Vector3d& b = out.vertices[size_t(t[1])];
    const Eigen::Vector3d c = (a + b + out.vertices[size_t(t[2])]) / 3.0;
    const Eigen::Vector3d mid = 0.5 * (a + b);
    out.vertices.push_back(mid + 0.6 * (mid - c));
    out.triangles.push_back({t[0], t[1], int32_t(out.vertices.size() - 1)});
  }
  return out;
}

// The union of filled cubes of edge `size` mm on a grid (cell (i,j,k) is the cube at
// size * (i,j,k)), as one closed, outward-oriented mesh: the faces between a filled and an
// empty cell, corners shared. Cells that touch only along an edge or at a corner would make
// the surface non-manifold there: the caller avoids them.
inline TriMesh makeCubeFigure(const std::vector<std::array<int, 3>>& cells, double size) {
  std::map<std::array<int, 3>, bool> filled;
  for (const auto& c : cells) filled[c] = true;
  TriMesh m;
  std::map<std::array<int, 3>, int32_t> corner;
  auto vertex = [&](std::array<int, 3> p) {
    const auto it = corner.find(p);
    if (it != corner.end()) return it->second;
    m.vertices.emplace_back(size * p[0], size * p[1], size * p[2]);
    return corner[p] = int32_t(m.vertices.size() - 1);
  };
  for (const auto& [c, unused] : filled) {
    (void)unused;
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        std::array<int, 3> n = c;
        n[size_t(axis)] += side ? 1 : -1;
        if (filled.count(n)) continue;
        // The face's corners, counter-clockwise seen from outside.
        const int u = (axis + 1) % 3, v = (axis + 2) % 3;
        std::array<int, 3> q[4];
        for (int k = 0; k < 4; ++k) {
          q[k] = c;
          q[k][size_t(axis)] += side;
        }
        q[1][size_t(u)] += 1;
        q[2][size_t(u)] += 1;
        q[2][size_t(v)] += 1;
        q[3][size_t(v)] += 1;
        int32_t id[4];
        for (int k = 0; k < 4; ++k) id[k] = vertex(q[k]);
        if (side) {
          m.triangles.push_back({id[0], id[1], id[2]});
          m.triangles.push_back({id[0], id[2], id[3]});
        } else {
          m.triangles.push_back({id[0], id[2], id[1]});
          m.triangles.push_back({id[0], id[3], id[2]});
        }
      }
  }
  return m;
}

// A three-legged stool of 4 mm cubes: a plate 60 x 60 x 8 mm on three legs 8 x 8 x 8 mm, two
// at the corners (0, 0) and (52, 0) mm, one at the middle of the far side (26..34, 52..60) mm;
// the feet at z = 0.
inline TriMesh makeStool() {
  std::vector<std::array<int, 3>> cells;
  for (int i = 0; i < 15; ++i)
    for (int j = 0; j < 15; ++j)
      for (int k = 2; k < 4; ++k) cells.push_back({i, j, k});
  const int legs[3][2] = {{0, 0}, {13, 0}, {6, 13}};
  for (const auto& l : legs)
    for (int i = 0; i < 2; ++i)
      for (int j = 0; j < 2; ++j)
        for (int k = 0; k < 2; ++k) cells.push_back({l[0] + i, l[1] + j, k});
  return makeCubeFigure(cells, 4.0);
}

// Writes a mesh as OBJ (1-based faces, 17 significant digits).
inline void writeObjFile(const std::filesystem::path& path, const TriMesh& m) {
  std::ofstream f(path);
  f.precision(17);
  for (const auto& v : m.vertices) f << "v " << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const auto& t : m.triangles) f << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
}

}  // namespace sfcarve::testing
