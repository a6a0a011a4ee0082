// Post-dither refinement speed on a carve-sized problem, at 1 and 2 threads in one process:
//   cmake --build build-refine --target bench_refine -j2 && build-refine/bin/bench_refine
// Problem: a ball of ~24k carvable cells inside a solid layer 2 cells thick (1 mm cells, tau_min 0.268 as on the samples at t_min 0.25 mm)
// with a bang-bang tau field like the continuous optimum of an unreachable stand target (cells
// beyond a tilted plane empty, the others solid, a band of intermediate tau in between),
// dithered, then refined towards a target on the empty side. Arg: threads.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "sfcarve/optimize/dither.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/optimize/refine.h"
#include "sfcarve/goals/stand.h"

namespace {

using sfcarve::CellGrid;
using sfcarve::Ijk;

struct Problem {
  std::shared_ptr<const CellGrid> grid;
  sfcarve::Moments body;
  std::shared_ptr<const sfcarve::Objective> spec;
  sfcarve::DitherResult dithered;
  double tau_min = 0.0;
};

Problem makeProblem() {
  Problem p;
  auto g = std::make_shared<CellGrid>();
  g->geom = sfcarve::LatticeGeometry::make(1.0, 30.0);
  // Body: cells within radius 20; carvable: within 18 (the rest is the solid shell region).
  for (int i = -21; i < 21; ++i)
    for (int j = -21; j < 21; ++j)
      for (int k = -21; k < 21; ++k) {
        const double x = i + 0.5, y = j + 0.5, z = k + 0.5, rr = x * x + y * y + z * z;
        if (rr >= 20.0 * 20.0) continue;
        p.body += sfcarve::boxMoments(g->geom, Eigen::Vector3d(i, j, k), Eigen::Vector3d(i + 1, j + 1, k + 1));
        if (rr < 18.0 * 18.0) g->cells.push_back(Ijk(i, j, k));
      }
  g->rebuildLookup();
  p.grid = g;
  const Eigen::Vector3d com = p.body.centreOfMass();
  const Eigen::Vector2d dir(0.8, 0.6);  // the empty side
  p.spec = std::make_shared<sfcarve::StandObjective>(Eigen::Vector2d(com.head<2>() - 30.0 * dir));  // unreachable: mass must go from the +dir side
  p.tau_min = sfcarve::tauMinFromMm(g->geom, 0.25);
  std::vector<double> tau(g->size());
  for (size_t c = 0; c < g->size(); ++c) {
    const Eigen::Vector3d q = sfcarve::cellCentre(g->geom, g->cells[c]) - com;
    const double s = q.head<2>().dot(dir) + 0.2 * q.z();
    tau[c] = std::clamp(0.5 * (0.5 - s / 3.0), 0.0, 0.5);  // band of ~3 mm
  }
  sfcarve::DitherOptions o;
  o.tau_min = p.tau_min;
  p.dithered = sfcarve::dither(g, tau, o);
  return p;
}

void BM_Refine(benchmark::State& state) {
  static const Problem p = makeProblem();
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(state.range(0)));
  sfcarve::RefineOptions o;
  o.tau_min = p.tau_min;
  o.min_void_width = 0.5;  // 2 samples at N = 4
  sfcarve::RefineResult r;
  for (auto _ : state) {
    state.PauseTiming();
    sfcarve::DitherResult d = p.dithered;
    state.ResumeTiming();
    r = sfcarve::refine(p.body, *p.spec, &d, o);
    // Not DoNotOptimize(r.energy_after): with this GCC and Google Benchmark, DoNotOptimize on a
    // double lvalue corrupted the value (read back garbage afterwards).
    benchmark::DoNotOptimize(r.moves_accepted);
  }
  state.counters["cells"] = double(p.grid->size());
  state.counters["passes"] = r.passes;
  state.counters["accepted"] = double(r.moves_accepted);
  state.counters["tried"] = double(r.moves_tried);
  state.counters["dist_before_mm"] = std::sqrt(2 * r.energy_before);
  state.counters["dist_after_mm"] = std::sqrt(2 * r.energy_after);
  for (int k = 0; k < sfcarve::kNumRefineMoves; ++k)
    state.counters[sfcarve::refineMoveName(sfcarve::RefineMove(k))] = double(r.accepted[size_t(k)]);
}
BENCHMARK(BM_Refine)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
