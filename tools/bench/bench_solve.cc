// Continuous stand solve (docs/method.md section 7: about 0.02 s at 5k cells, 0.19 s at 40k
// cells on 2 cores). Problem: an n^3 block of carvable cells (n = 17: 4,913 cells; n = 34: 39,304)
// in a lattice-box body with a solid margin; the target is offset from the solid centre of
// mass by 3% of the block's extent (reachable). Args: {n, num_threads, method} with method 0 =
// SolveMethod::kCeres, 1 = kLowRank (TBB limited to num_threads by tbb::global_control).
//
//   cmake --build build --target bench_solve -j2
//   build/bin/bench_solve
#include <benchmark/benchmark.h>
#include <glog/logging.h>
#include <tbb/global_control.h>

#include <memory>

#include "sfcarve/lattice/integrals.h"
#include "sfcarve/optimize/solve.h"
#include "sfcarve/goals/stand.h"

namespace {

using sfcarve::Ijk;

struct StandProblem {
  sfcarve::SolveInput input;
  sfcarve::SolveOptions options;
};

StandProblem makeStandProblem(int n, int threads, int method) {
  StandProblem p;
  auto grid = std::make_shared<sfcarve::CellGrid>();
  grid->geom = sfcarve::LatticeGeometry::make(2.0, 30.0, Eigen::Vector3d(10.0, -5.0, 0.0));
  grid->cells.reserve(size_t(n) * n * n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) grid->cells.push_back(Ijk(i, j, k));
  grid->rebuildLookup();
  p.input.body = sfcarve::boxMoments(grid->geom, Eigen::Vector3d(-2.0, -2.0, -2.0),
                                     Eigen::Vector3d(n + 3.0, n + 2.0, n + 2.0));
  p.input.grid = grid;
  const Eigen::Vector3d c = p.input.body.centreOfMass();
  const double extent = n * grid->geom.edge_mm;
  p.options.objective = std::make_shared<sfcarve::StandObjective>(
      Eigen::Vector2d(Eigen::Vector2d(c.x(), c.y()) + 0.03 * extent * Eigen::Vector2d(0.8, -0.6)));
  p.options.num_threads = threads;
  p.options.method = method == 0 ? sfcarve::SolveMethod::kCeres : sfcarve::SolveMethod::kLowRank;
  return p;
}

void BM_SolveStand(benchmark::State& state) {
  const StandProblem p =
      makeStandProblem(int(state.range(0)), int(state.range(1)), int(state.range(2)));
  tbb::global_control gc(tbb::global_control::max_allowed_parallelism, size_t(state.range(1)));
  sfcarve::SolveResult r;
  for (auto _ : state) {
    r = sfcarve::solveContinuous(p.input, p.options);
    benchmark::DoNotOptimize(r.final_cost);
  }
  state.counters["cells"] = double(p.input.grid->size());
  state.counters["iters"] = r.iterations;
  state.counters["rounds"] = r.rounds;
  state.counters["dist_mm"] = r.distance_mm;
  state.counters["solve_s"] = r.seconds;
}

BENCHMARK(BM_SolveStand)
    ->ArgsProduct({{17, 34, 62}, {1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

// BENCHMARK_MAIN(), with glog quiet (Ceres logs through it; its lines are not for the table).
int main(int argc, char** argv) {
  FLAGS_minloglevel = google::GLOG_FATAL;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
