// Timing of verifyMesh on a 200 mm tall capsule and a 200 mm sphere with support-free
// rhombohedral voids, at 0.2 mm layers and 0.05 mm pixels, with 1 and 2 threads in the same
// process (the ratio of the two is the parallel speed-up).
//   build-*/bin/bench_verify
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/core/mesh.h"
#include "sfcarve/check/verify.h"

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using sfcarve::TriMesh;

// Capsule of radius r from z = 0 to z = height, n segments around, m rings per hemisphere.
TriMesh capsule(double r, double height, int n, int m) {
  std::vector<Vector2d> prof;  // (radius, z), from the bottom pole to the top pole
  for (int i = 0; i <= m; ++i) {
    const double a = -M_PI / 2 + M_PI / 2 * i / m;
    prof.push_back({r * std::cos(a), r + r * std::sin(a)});
  }
  const int cyl = int(std::ceil((height - 2 * r) / 2.0));
  for (int i = 1; i < cyl; ++i) prof.push_back({r, r + (height - 2 * r) * i / cyl});
  for (int i = 0; i <= m; ++i) {
    const double a = M_PI / 2 * i / m;
    prof.push_back({r * std::cos(a), height - r + r * std::sin(a)});
  }
  prof.front().x() = prof.back().x() = 0.0;
  TriMesh t;
  const int rings = int(prof.size()) - 2;
  t.vertices.push_back({0, 0, prof.front().y()});
  for (int k = 1; k <= rings; ++k)
    for (int j = 0; j < n; ++j) {
      const double a = 2 * M_PI * j / n;
      t.vertices.push_back({prof[k].x() * std::cos(a), prof[k].x() * std::sin(a), prof[k].y()});
    }
  t.vertices.push_back({0, 0, prof.back().y()});
  const int top = int(t.vertices.size()) - 1;
  auto v = [&](int k, int j) { return 1 + (k - 1) * n + j % n; };
  for (int j = 0; j < n; ++j) {
    t.triangles.push_back({0, v(1, j + 1), v(1, j)});
    for (int k = 1; k < rings; ++k) {
      t.triangles.push_back({v(k, j), v(k, j + 1), v(k + 1, j + 1)});
      t.triangles.push_back({v(k, j), v(k + 1, j + 1), v(k + 1, j)});
    }
    t.triangles.push_back({top, v(rings, j), v(rings, j + 1)});
  }
  return t;
}

// Capsule plus the hollow boxes [0.1, 0.9]^3 of every 30-degree lattice cell (edge 15 mm)
// that lies 3 mm inside the capsule, as inward-facing shells.
TriMesh capsuleWithVoids(double r, double height) {
  TriMesh mesh = capsule(r, height, 512, 96);
  const auto g = sfcarve::LatticeGeometry::make(15.0, 30.0, Vector3d(0, 0, 0));
  auto inside = [&](const Vector3d& p) {
    const double zc = std::clamp(p.z(), r, height - r);
    return (p - Vector3d(0, 0, zc)).norm() < r - 3.0;
  };
  const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                       {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j)
      for (int k = -20; k <= 20; ++k) {
        TriMesh cell;
        bool ok = true;
        for (int c = 0; c < 8 && ok; ++c) {
          const Vector3d u(i + (c & 1 ? 0.9 : 0.1), j + (c & 2 ? 0.9 : 0.1),
                           k + (c & 4 ? 0.9 : 0.1));
          cell.vertices.push_back(g.toWorld(u));
          ok = inside(cell.vertices.back());
        }
        if (!ok) continue;
        for (const auto& f : q) {
          cell.triangles.push_back({f[0], f[1], f[2]});
          cell.triangles.push_back({f[0], f[2], f[3]});
        }
        mesh.append(cell, /*flip=*/true);
      }
  return mesh;
}

void runVerify(benchmark::State& state, const TriMesh& mesh) {
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
  sfcarve::VerifyOptions o;  // 0.2 mm layers, 0.05 mm pixels, 45 deg
  o.stand = o.spin = true;
  bool passed = false;
  for (auto _ : state) {
    const sfcarve::VerifyReport r = verifyMesh(mesh, o);
    passed = r.print.islands_void.regions == 0 && r.print.overhang_void.regions == 0;
    state.counters["layers"] = r.print.layers;
    state.counters["voids"] = double(r.topology.void_shells);
    state.counters["px_w"] = r.print.grid_width;
  }
  state.counters["triangles"] = double(mesh.triangles.size());
  state.counters["print_ok"] = passed ? 1 : 0;
}

// 200 mm tall capsule, radius 60 mm.
void BM_VerifyCapsule200mm(benchmark::State& state) {
  static const TriMesh mesh = capsuleWithVoids(60.0, 200.0);
  runVerify(state, mesh);
}
BENCHMARK(BM_VerifyCapsule200mm)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime();

// 200 mm diameter sphere: the full 4000 x 4000 pixel grid.
void BM_VerifySphere200mm(benchmark::State& state) {
  static const TriMesh mesh = capsuleWithVoids(100.0, 200.0);
  runVerify(state, mesh);
}
BENCHMARK(BM_VerifySphere200mm)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
