// Ghost-cell dithering speed (paper: 0.12 s at ~40k cells). Run:
//   cmake --build build-dither --target bench_dither -j2 && build-dither/bin/bench_dither
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "sfcarve/optimize/dither.h"
#include "sfcarve/lattice/support.h"

namespace {

using sfcarve::CellGrid;
using sfcarve::Ijk;

constexpr double kTauMin = 0.05;

// shape 0: 34^3 block (39,304 cells); shape 1: ball of radius 21.2 (~40k cells).
std::shared_ptr<const CellGrid> makeGrid(int shape) {
  auto g = std::make_shared<CellGrid>();
  g->geom = sfcarve::LatticeGeometry::make(5.0, 30.0);
  if (shape == 0) {
    for (int i = 0; i < 34; ++i)
      for (int j = 0; j < 34; ++j)
        for (int k = 0; k < 34; ++k) g->cells.push_back(Ijk(i, j, k));
  } else {
    const double r = 21.2;
    for (int i = -22; i < 22; ++i)
      for (int j = -22; j < 22; ++j)
        for (int k = -22; k < 22; ++k) {
          const double x = i + 0.5, y = j + 0.5, z = k + 0.5;
          if (x * x + y * y + z * z < r * r) g->cells.push_back(Ijk(i, j, k));
        }
  }
  g->rebuildLookup();
  return g;
}

// Smooth pattern: about half the cells below tau_min / 2, a band of non-seed ghosts, the rest
// printable.
std::vector<double> makeTau(const CellGrid& g) {
  std::vector<double> tau(g.size());
  for (size_t c = 0; c < g.size(); ++c) {
    const Ijk& p = g.cells[c];
    const double s = std::sin(0.31 * p.x()) * std::cos(0.27 * p.y()) + 0.5 * std::sin(0.23 * p.z());
    tau[c] = std::clamp(kTauMin * (0.5 + 1.2 * s), 0.0, 0.5);
  }
  return tau;
}

void BM_Dither(benchmark::State& state) {
  const auto grid = makeGrid(int(state.range(0)));
  const auto tau = makeTau(*grid);
  sfcarve::DitherOptions o;
  o.tau_min = kTauMin;
  o.naive = state.range(1) != 0;
  sfcarve::DitherResult r;
  for (auto _ : state) {
    r = sfcarve::dither(grid, tau, o);
    benchmark::DoNotOptimize(r.num_opened_faces);
  }
  int64_t seedable = 0;
  for (const double t : tau) seedable += t < 0.5 * kTauMin;
  state.counters["cells"] = double(grid->size());
  state.counters["ghosts"] = double(r.num_ghosts);
  state.counters["below_half"] = double(seedable);
  state.counters["opened"] = double(r.num_opened_faces);
  state.counters["refused"] = double(r.num_refused);
  state.counters["cavities"] = double(r.num_cavities);
  state.counters["evals"] = double(r.num_face_evaluations);
}
BENCHMARK(BM_Dither)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"ball", "naive"})
    ->Unit(benchmark::kMillisecond);

// The independent full checker on the dithered structure (verification cost, not per trial).
void BM_IsSupportFree(benchmark::State& state) {
  const auto grid = makeGrid(int(state.range(0)));
  sfcarve::DitherOptions o;
  o.tau_min = kTauMin;
  const auto r = sfcarve::dither(grid, makeTau(*grid), o);
  bool ok = false;
  for (auto _ : state) benchmark::DoNotOptimize(ok = sfcarve::isSupportFree(r.structure));
  state.counters["support_free"] = ok;
}
BENCHMARK(BM_IsSupportFree)->Arg(0)->Arg(1)->ArgName("ball")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
