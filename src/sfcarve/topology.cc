// Edge-based topology (sorted half-edge records + union-find) and vertex welding (hashing).
#include "sfcarve/topology.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include "sfcarve/union_find.h"

namespace sfcarve {
namespace {

// One directed use of an undirected edge {lo, hi} by a triangle.
struct EdgeUse {
  uint64_t key;     // (lo << 32) | hi with lo < hi
  int32_t tri;      // triangle id
  int32_t forward;  // 1 when the triangle traverses lo -> hi
};

bool repeatsIndex(const std::array<int32_t, 3>& t) {
  return t[0] == t[1] || t[1] == t[2] || t[2] == t[0];
}

// Zero area relative to the triangle's size (exactly collinear up to rounding).
bool zeroArea(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, bc = c - b;
  const double l2 = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  return ab.cross(ac).norm() <= 1e-12 * l2;
}

// Bit pattern of a coordinate with -0.0 folded onto +0.0.
uint64_t bitsOf(double x) {
  if (x == 0.0) x = 0.0;
  uint64_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

struct ExactKey {
  uint64_t x, y, z;
  bool operator==(const ExactKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct ExactKeyHash {
  size_t operator()(const ExactKey& k) const {
    uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
    h ^= (k.y + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2)) * 0xC2B2AE3D27D4EB4Full;
    h ^= (k.z + 0x165667B19E3779F9ull + (h << 6) + (h >> 2)) * 0x94D049BB133111EBull;
    return static_cast<size_t>(h ^ (h >> 31));
  }
};

struct CellKey {
  int64_t i, j, k;
  bool operator==(const CellKey& o) const { return i == o.i && j == o.j && k == o.k; }
};
struct CellKeyHash {
  size_t operator()(const CellKey& c) const {
    uint64_t h = static_cast<uint64_t>(c.i) * 73856093ull;
    h ^= static_cast<uint64_t>(c.j) * 19349663ull + 0x9E3779B97F4A7C15ull + (h << 6);
    h ^= static_cast<uint64_t>(c.k) * 83492791ull + (h >> 2);
    return static_cast<size_t>(h * 0xC2B2AE3D27D4EB4Full);
  }
};

}  // namespace

size_t MeshTopology::voidShells() const {
  return static_cast<size_t>(
      std::count_if(shells.begin(), shells.end(), [](const ShellInfo& s) { return s.is_void; }));
}

MeshTopology analyzeTopology(const TriMesh& mesh) {
  MeshTopology topo;
  const size_t nt = mesh.triangles.size();
  if (nt == 0) return topo;

  std::vector<EdgeUse> uses;
  uses.reserve(3 * nt);
  std::vector<char> usable(nt, 1);
  for (size_t f = 0; f < nt; ++f) {
    const auto& t = mesh.triangles[f];
    if (repeatsIndex(t)) {
      ++topo.degenerate_triangles;
      usable[f] = 0;  // contributes no edges
      continue;
    }
    if (zeroArea(mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]])) {
      ++topo.degenerate_triangles;  // still part of the surface's connectivity
    }
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = static_cast<uint32_t>(t[e]);
      const uint32_t b = static_cast<uint32_t>(t[(e + 1) % 3]);
      const bool fwd = a < b;
      const uint64_t lo = fwd ? a : b, hi = fwd ? b : a;
      uses.push_back({(lo << 32) | hi, static_cast<int32_t>(f), fwd ? 1 : 0});
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& p, const EdgeUse& q) {
    return p.key < q.key || (p.key == q.key && p.tri < q.tri);
  });

  UnionFind uf(nt);
  for (size_t i = 0; i < uses.size();) {
    size_t j = i + 1;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    const size_t n = j - i;
    if (n == 1) {
      ++topo.boundary_edges;
    } else if (n > 2) {
      ++topo.nonmanifold_edges;
    } else if (uses[i].forward == uses[i + 1].forward) {
      ++topo.misoriented_edges;
    }
    for (size_t k = i + 1; k < j; ++k) uf.unite(uses[i].tri, uses[k].tri);
    i = j;
  }

  // Components in order of their first (smallest) triangle id, which is also their root.
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  mesh.bounds(&lo, &hi);
  const Eigen::Vector3d r = 0.5 * (lo + hi);
  std::vector<int32_t> shell_of(nt, -1);
  for (size_t f = 0; f < nt; ++f) {
    if (!usable[f]) continue;
    const int32_t root = uf.find(static_cast<int32_t>(f));
    if (shell_of[root] < 0) {
      shell_of[root] = static_cast<int32_t>(topo.shells.size());
      topo.shells.emplace_back();
    }
    ShellInfo& s = topo.shells[shell_of[root]];
    s.triangles.push_back(static_cast<int32_t>(f));
    const auto& t = mesh.triangles[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]] - r;
    const Eigen::Vector3d b = mesh.vertices[t[1]] - r;
    const Eigen::Vector3d c = mesh.vertices[t[2]] - r;
    s.signed_volume_mm3 += a.dot(b.cross(c)) / 6.0;
  }
  for (auto& s : topo.shells) s.is_void = s.signed_volume_mm3 < 0.0;
  return topo;
}

TriMesh weldVertices(const TriMesh& mesh, double tol_mm) {
  TriMesh out;
  const size_t nv = mesh.vertices.size();
  std::vector<int32_t> remap(nv, -1);
  out.vertices.reserve(nv);
  if (!(tol_mm > 0.0)) {
    std::unordered_map<ExactKey, int32_t, ExactKeyHash> index;
    index.reserve(nv);
    for (size_t i = 0; i < nv; ++i) {
      const auto& v = mesh.vertices[i];
      const ExactKey key{bitsOf(v.x()), bitsOf(v.y()), bitsOf(v.z())};
      auto [it, inserted] = index.emplace(key, static_cast<int32_t>(out.vertices.size()));
      if (inserted) out.vertices.push_back(v);
      remap[i] = it->second;
    }
  } else {
    // Grid of cell size tol: a vertex within tol of a representative lies in one of the 27
    // neighbouring cells. Each vertex joins the earliest representative within tol.
    std::unordered_map<CellKey, std::vector<int32_t>, CellKeyHash> grid;
    grid.reserve(nv);
    const double inv = 1.0 / tol_mm, tol2 = tol_mm * tol_mm;
    for (size_t i = 0; i < nv; ++i) {
      const auto& v = mesh.vertices[i];
      const CellKey c{static_cast<int64_t>(std::floor(v.x() * inv)),
                      static_cast<int64_t>(std::floor(v.y() * inv)),
                      static_cast<int64_t>(std::floor(v.z() * inv))};
      int32_t best = -1;
      for (int64_t di = -1; di <= 1; ++di) {
        for (int64_t dj = -1; dj <= 1; ++dj) {
          for (int64_t dk = -1; dk <= 1; ++dk) {
            auto it = grid.find({c.i + di, c.j + dj, c.k + dk});
            if (it == grid.end()) continue;
            for (int32_t rep : it->second) {
              if ((out.vertices[rep] - v).squaredNorm() <= tol2 && (best < 0 || rep < best)) {
                best = rep;
              }
            }
          }
        }
      }
      if (best < 0) {
        best = static_cast<int32_t>(out.vertices.size());
        out.vertices.push_back(v);
        grid[c].push_back(best);
      }
      remap[i] = best;
    }
  }
  out.triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    const std::array<int32_t, 3> w{remap[t[0]], remap[t[1]], remap[t[2]]};
    if (!repeatsIndex(w)) out.triangles.push_back(w);
  }
  return out;
}

}  // namespace sfcarve
