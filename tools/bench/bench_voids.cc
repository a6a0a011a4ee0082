// meshVoids on ~40k cells (34^3 block, 2 mm cells) at 1 and 2 threads:
//   BM_MeshVoidsIsolated/threads/N : isolated hollow cells, tau = 0.2.
//   BM_MeshVoidsDithered/threads/N : a random tau field dithered at tau_min = 0.127 (40% of the
//     cells dither seeds, 10% more in the ghost range): merged cavities with steps and internal
//     fins of 2 tau_min, the case carve meets with N = autoSamplesPerCell(0.127) = 8.
// Counters: fill_s / mesh_s (seconds per call, from VoidMeshResult), triangles, tris_per_cell
// (per carved cell), fallbacks, dev (max deviation, samples).
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <memory>
#include <random>
#include <vector>

#include "sfcarve/optimize/dither.h"
#include "sfcarve/voids/voids.h"

namespace {

std::shared_ptr<sfcarve::CellGrid> blockGrid(int n) {
  auto g = std::make_shared<sfcarve::CellGrid>();
  g->geom = sfcarve::LatticeGeometry::make(2.0, 30.0);
  for (int k = 0; k < n; ++k)
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) g->cells.emplace_back(i, j, k);
  g->rebuildLookup();
  return g;
}

sfcarve::Structure ditheredBlock(int n, double tau_min) {
  auto g = blockGrid(n);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::vector<double> tau(g->size());
  for (double& t : tau) {
    const double r = u01(rng);
    if (r < 0.4) {
      t = 0.5 * tau_min * u01(rng);
    } else if (r < 0.5) {
      t = tau_min * (0.5 + 0.5 * u01(rng));
    } else {
      t = tau_min + (0.45 - tau_min) * u01(rng);
    }
  }
  sfcarve::DitherOptions o;
  o.tau_min = tau_min;
  return sfcarve::dither(g, tau, o).structure;
}

void run(benchmark::State& state, const sfcarve::Structure& s) {
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
  sfcarve::VoidMeshOptions o;
  o.samples_per_cell = int(state.range(1));
  double fill = 0.0, mesh = 0.0;
  sfcarve::VoidMeshResult r;
  for (auto _ : state) {
    r = sfcarve::meshVoids(s, o);
    fill += r.fill_seconds;
    mesh += r.mesh_seconds;
    benchmark::DoNotOptimize(r.mesh.triangles.data());
  }
  const double it = double(state.iterations());
  state.counters["fill_s"] = fill / it;
  state.counters["mesh_s"] = mesh / it;
  state.counters["triangles"] = double(r.triangles);
  state.counters["tris_per_cell"] = double(r.triangles) / double(r.carved_cells);
  state.counters["fallbacks"] = double(r.fallbacks);
  state.counters["dev"] = r.max_deviation_samples;
  state.counters["closed"] = r.closed ? 1.0 : 0.0;
}

void BM_MeshVoidsIsolated(benchmark::State& state) {
  static const sfcarve::Structure s = sfcarve::Structure::uniform(blockGrid(34), 0.2);
  run(state, s);
}
BENCHMARK(BM_MeshVoidsIsolated)
    ->Args({1, 4})->Args({2, 4})->Args({2, 8})
    ->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

void BM_MeshVoidsDithered(benchmark::State& state) {
  static const sfcarve::Structure s = ditheredBlock(34, 0.127);  // 39,304 cells
  run(state, s);
}
BENCHMARK(BM_MeshVoidsDithered)
    ->Args({1, 4})->Args({2, 4})->Args({1, 8})->Args({2, 8})->Args({2, 16})
    ->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
