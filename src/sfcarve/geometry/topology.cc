// Edge-based topology (sorted half-edge records + union-find); vertex welding via mesh_cleanup.
#include "sfcarve/geometry/topology.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "sfcarve/geometry/mesh_cleanup.h"
#include "sfcarve/core/union_find.h"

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
  const std::vector<int32_t> rep = weldPoints(mesh.vertices, tol_mm);
  TriMesh out;
  std::vector<int32_t> remap(rep.size(), -1);  // representatives in first-occurrence order
  for (size_t i = 0; i < rep.size(); ++i) {
    if (rep[i] == static_cast<int32_t>(i)) {
      remap[i] = static_cast<int32_t>(out.vertices.size());
      out.vertices.push_back(mesh.vertices[i]);
    } else {
      remap[i] = remap[rep[i]];  // rep[i] < i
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
