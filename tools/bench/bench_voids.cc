// meshVoids on ~40k isolated hollow cells (34^3 block, tau = 0.2, N = 4) at 1 and 2 threads.
// Counters: fill_s / mesh_s (seconds per call, from VoidMeshResult), triangles, tris_per_cell.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <memory>

#include "sfcarve/voids.h"

namespace {

sfcarve::Structure isolatedBlock(int n, double tau) {
  auto g = std::make_shared<sfcarve::CellGrid>();
  g->geom = sfcarve::LatticeGeometry::make(2.0, 30.0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) g->cells.emplace_back(i, j, k);
  g->rebuildLookup();
  return sfcarve::Structure::uniform(g, tau);
}

void BM_MeshVoids(benchmark::State& state) {
  static const sfcarve::Structure s = isolatedBlock(34, 0.2);  // 39,304 cells
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
  sfcarve::VoidMeshOptions o;
  double fill = 0.0, mesh = 0.0;
  size_t tris = 0, fallbacks = 0;
  for (auto _ : state) {
    const sfcarve::VoidMeshResult r = sfcarve::meshVoids(s, o);
    fill += r.fill_seconds;
    mesh += r.mesh_seconds;
    tris = r.triangles;
    fallbacks = r.fallbacks;
    benchmark::DoNotOptimize(r.mesh.triangles.data());
  }
  const double it = double(state.iterations());
  state.counters["fill_s"] = fill / it;
  state.counters["mesh_s"] = mesh / it;
  state.counters["triangles"] = double(tris);
  state.counters["tris_per_cell"] = double(tris) / double(s.grid->size());
  state.counters["fallbacks"] = double(fallbacks);
}
BENCHMARK(BM_MeshVoids)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->Iterations(2)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
