#include "sfcarve/optimize/solve.h"

#include <ceres/ceres.h>
#define SFCARVE_CANCEL_CERES
#include "sfcarve/core/detail/cancel_hooks.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "sfcarve/core/detail/blocks.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/format_text.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {

namespace {

// One residual block over every free cell: parameter block b holds the tau of the free cells
// b * block_cells ... (block_cells of them, the last block the rest).
class UniformTauCost final : public ceres::CostFunction {
 public:
  UniformTauCost(const UniformTauObjective* objective, size_t block_cells)
      : objective_(objective), block_cells_(block_cells) {
    set_num_residuals(objective->numResiduals());
    const size_t m = objective->numCells();
    for (size_t b = 0; b < m; b += block_cells)
      mutable_parameter_block_sizes()->push_back(
          static_cast<int32_t>(std::min(block_cells, m - b)));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return objective_->Evaluate(parameters, block_cells_, residuals, jacobians);
  }

 private:
  const UniformTauObjective* objective_;
  size_t block_cells_;
};

// Stops Ceres once the cost is below an absolute tolerance (Ceres has only relative ones).
class CostBelow final : public ceres::IterationCallback {
 public:
  explicit CostBelow(double tolerance) : tolerance_(tolerance) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    return summary.cost <= tolerance_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY
                                      : ceres::SOLVER_CONTINUE;
  }

 private:
  double tolerance_;
};

// Counts solver iterations on a WorkMeter (run_context.h).
class CountIterations final : public ceres::IterationCallback {
 public:
  explicit CountIterations(WorkMeter* meter) : meter_(meter) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    meter_->add(1);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  WorkMeter* meter_;
};

double meanOffset(const FaceOffsets& o) {
  double s = 0.0;
  for (double x : o) s += x;
  return s / 6.0;
}

// Max-norm of the projected gradient J^T r over x in [0, 1/2]^m (jac column major, k x m);
// grad (optional) receives the gradient.
double projectedGradientOf(const std::vector<double>& x, const std::vector<double>& r,
                           const std::vector<double>& jac, std::vector<double>* grad = nullptr) {
  const size_t k = r.size();
  double worst = 0.0;
  for (size_t i = 0; i < x.size(); ++i) {
    double g = 0.0;
    for (size_t j = 0; j < k; ++j) g += jac[i * k + j] * r[j];
    if (grad) (*grad)[i] = g;
    const double v = x[i] <= 0.0 ? std::max(0.0, -g) : x[i] >= 0.5 ? std::max(0.0, g) : std::abs(g);
    worst = std::max(worst, v);
  }
  return worst;
}

// ---- The low-rank LM solver (SolveMethod::kLowRank, solve.h) ----

constexpr size_t kBlock = UniformTauObjective::kEvalBlock;  // cells per pass block
constexpr int kMaxClampPasses = 32;
constexpr int kMaxK = 7;  // residuals at most

using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxK, kMaxK>;
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxK, 1>;

// Runs f(begin, end, &value) for every block of kBlock cells out of m (blocks.h), collecting
// one T per block; returns the blocks' values in block order (the caller sums them in that
// order).
template <typename T, typename F>
std::vector<T> mapBlocks(size_t m, const T& zero, const F& f) {
  std::vector<T> out(numBlocks(m, kBlock), zero);
  forEachBlock(m, kBlock, [&](size_t b, size_t e, size_t blk) { f(b, e, &out[blk]); });
  return out;
}

// Per-block sums of a pass: the k x k matrix sum J_i J_i^T over the unclamped free cells, the
// k-vectors sum J_i delta_i over the clamped cells and over all moved cells, and counters.
struct PassSums {
  SmallMatrix mm;
  SmallVector clamped_jd, all_jd;
  double step_sq = 0.0, x_sq = 0.0, pg = 0.0;
  size_t num_new_clamped = 0, num_free = 0;
  explicit PassSums(int k = 0)
      : mm(SmallMatrix::Zero(k, k)),
        clamped_jd(SmallVector::Zero(k)),
        all_jd(SmallVector::Zero(k)) {}
  void add(const PassSums& o) {
    mm += o.mm;
    clamped_jd += o.clamped_jd;
    all_jd += o.all_jd;
    step_sq += o.step_sq;
    x_sq += o.x_sq;
    pg = std::max(pg, o.pg);
    num_new_clamped += o.num_new_clamped;
    num_free += o.num_free;
  }
};

struct LowRankOutcome {
  int iterations = 0;
  bool converged = false;
  std::string message, stopped_early;  // why it stopped; SolveResult::stopped_early
};

// SolveResult::stopped_early texts: "the iteration limit (200) was reached", ...
std::string limitReached(const char* limit, double value, const char* unit = "") {
  return formatText("the %s limit (%g%s) was reached", limit, value, unit);
}
std::string ceresStoppedEarly(const ceres::Solver::Summary& s, const SolveOptions& o) {
  if (s.termination_type == ceres::NO_CONVERGENCE)  // an iteration or time limit
    return int(s.iterations.size()) > o.max_iterations ? limitReached("iteration", o.max_iterations)
                                                       : limitReached("time", o.max_seconds, " s");
  return s.message.find("consecutive invalid steps") != std::string::npos
             ? "no step lowered the cost (too many invalid steps in a row)"
             : "the solver stopped without converging: " + s.message;
}

double halfSquaredNorm(const std::vector<double>& r) {
  double c = 0.0;
  for (double v : r) c += 0.5 * v * v;
  return c;
}

// Minimises 0.5 |r(x)|^2 over x in [0, 1/2]^m from *x (in bounds). See solve.h.
LowRankOutcome solveLowRank(const UniformTauObjective& objective, const SolveOptions& options,
                            std::chrono::steady_clock::time_point t0, const RunContext& run,
                            std::vector<double>* xp) {
  std::vector<double>& x = *xp;
  const size_t m = x.size();
  const int k = objective.numResiduals();
  LowRankOutcome out;
  std::vector<double> r(static_cast<size_t>(k)), rt(r), jac(r.size() * m), xt(m), step(m);
  // Per cell: 0 = held this iteration, 1 = free, 2 = free but clamped to a bound in this step.
  std::vector<uint8_t> state(m, 0);
  WorkMeter meter(run, "solve", "iterations", options.max_iterations, true);
  double lambda = -1.0, nu = 2.0;
  bool need_jacobian = true;
  double cost = 0.0;
  PassSums base(k);  // sums over the free cells at the current x
  auto jcol = [&](size_t i) { return Eigen::Map<const SmallVector>(&jac[i * size_t(k)], k); };
  for (;;) {
    run.throwIfCancelled();
    if (need_jacobian) {
      if (!objective.Evaluate(x.data(), r.data(), jac.data())) {
        out.message = out.stopped_early = "the model became degenerate";
        return out;
      }
      cost = halfSquaredNorm(r);
      const Eigen::Map<const SmallVector> rv(r.data(), k);
      // Active set: hold cells at 1/2 (zero gradient) and at 0 with an outward gradient.
      const std::vector<PassSums> parts =
          mapBlocks(m, PassSums(k), [&](size_t b, size_t e, PassSums* s) {
            for (size_t i = b; i < e; ++i) {
              const auto ji = jcol(i);
              const double g = ji.dot(rv);
              const double pg = x[i] <= 0.0   ? std::max(0.0, -g)
                                : x[i] >= 0.5 ? std::max(0.0, g)
                                              : std::abs(g);
              s->pg = std::max(s->pg, pg);
              const bool hold = x[i] >= 0.5 || (x[i] <= 0.0 && g > 0.0);
              state[i] = hold ? 0 : 1;
              if (hold) continue;
              s->mm.noalias() += ji * ji.transpose();
              s->x_sq += x[i] * x[i];
              ++s->num_free;
            }
          });
      base = PassSums(k);
      for (const PassSums& p : parts) base.add(p);
      need_jacobian = false;
      if (cost <= options.cost_tolerance) {
        out.converged = true;
        out.message = "cost below cost_tolerance";
        return out;
      }
      if (base.pg <= options.gradient_tolerance || base.num_free == 0) {
        out.converged = true;
        out.message = "projected gradient below gradient_tolerance";
        return out;
      }
      if (lambda < 0.0) lambda = 1e-8 * std::max(base.mm.trace() / k, 1e-300);
    }
    if (out.iterations >= options.max_iterations) {
      out.message = "iteration limit";
      out.stopped_early = limitReached("iteration", options.max_iterations);
      return out;
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (elapsed >= options.max_seconds) {
      out.message = "time limit";
      out.stopped_early = limitReached("time", options.max_seconds, " s");
      return out;
    }
    ++out.iterations;
    meter.add(1);

    // The step: (M_U + lambda I) y = r + J_C delta_C, delta_U = -J_U^T y; clamp and repeat.
    const Eigen::Map<const SmallVector> rv(r.data(), k);
    SmallMatrix mu = base.mm;
    SmallVector rhs = rv;
    PassSums last(k);
    for (size_t i = 0; i < m; ++i)
      if (state[i] == 2) state[i] = 1;
    for (int pass = 0; pass < kMaxClampPasses; ++pass) {
      SmallMatrix a = mu;
      a.diagonal().array() += lambda;
      const SmallVector y = a.ldlt().solve(rhs);
      const bool last_pass = pass + 1 == kMaxClampPasses;
      const std::vector<PassSums> parts =
          mapBlocks(m, PassSums(k), [&](size_t b, size_t e, PassSums* s) {
            for (size_t i = b; i < e; ++i) {
              if (state[i] == 0) continue;
              const auto ji = jcol(i);
              if (state[i] == 1) {
                double d = -ji.dot(y);
                const double t = x[i] + d;
                if (!last_pass && (t < 0.0 || t > 0.5)) {
                  d = t < 0.0 ? -x[i] : 0.5 - x[i];
                  state[i] = 2;
                  ++s->num_new_clamped;
                }
                step[i] = d;
              }
              if (state[i] == 2) {
                s->clamped_jd.noalias() += ji * step[i];
              } else {
                s->mm.noalias() += ji * ji.transpose();
              }
              s->all_jd.noalias() += ji * step[i];
              s->step_sq += step[i] * step[i];
            }
          });
      last = PassSums(k);
      for (const PassSums& p : parts) last.add(p);
      if (last.num_new_clamped == 0) break;
      mu = last.mm;
      rhs = rv + last.clamped_jd;
    }
    // Trial point (projected: the last pass may leave steps outside the bounds).
    for (size_t i = 0; i < m; ++i)
      xt[i] = state[i] == 0 ? x[i] : std::clamp(x[i] + step[i], 0.0, 0.5);
    for (size_t i = 0; i < m; ++i)
      if (state[i] == 2) xt[i] = x[i] + step[i] <= 0.25 ? 0.0 : 0.5;  // exactly on the bound
    const double model_cost = 0.5 * (rv + last.all_jd).squaredNorm();
    const double predicted = cost - model_cost;
    double cost_t = std::numeric_limits<double>::infinity();
    if (objective.Evaluate(xt.data(), rt.data(), nullptr)) cost_t = halfSquaredNorm(rt);
    const double actual = cost - cost_t;
    const double rho = predicted > 0.0 ? actual / predicted : -1.0;
    if (std::isfinite(cost_t) && actual > 0.0 && rho > 1e-3) {
      x.swap(xt);
      need_jacobian = true;
      lambda *= std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3));
      nu = 2.0;
      if (cost_t <= options.cost_tolerance) {
        out.converged = true;
        out.message = "cost below cost_tolerance";
        return out;
      }
      if (actual <= options.function_tolerance * cost) {
        out.converged = true;
        out.message = "relative cost decrease below function_tolerance";
        return out;
      }
      if (std::sqrt(last.step_sq) <=
          options.parameter_tolerance * (std::sqrt(base.x_sq) + options.parameter_tolerance)) {
        out.converged = true;
        out.message = "relative step below parameter_tolerance";
        return out;
      }
    } else {
      lambda *= nu;
      nu *= 2.0;
      // The step is then a tiny projected gradient step: no decrease is possible any more.
      if (!(lambda <= 1e32 * std::max(base.mm.trace(), 1e-300))) {
        out.converged = true;
        out.message = "no decrease along the projected gradient";
        return out;
      }
    }
  }
}

}  // namespace

bool SolveOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!objective) why << "no objective given; ";
  if (method != SolveMethod::kAuto && method != SolveMethod::kLowRank &&
      method != SolveMethod::kCeres)
    why << "unknown method; ";
  if (!(tau_start >= 0.0 && tau_start < 0.5))
    why << "tau_start must be in [0, 0.5) (0.5 is a stationary point); ";
  if (max_iterations < 1) why << "max_iterations must be >= 1; ";
  if (num_threads < 1) why << "num_threads must be >= 1; ";
  if (!(function_tolerance > 0.0)) why << "function_tolerance must be > 0; ";
  if (!(gradient_tolerance >= 0.0)) why << "gradient_tolerance must be >= 0; ";
  if (!(parameter_tolerance >= 0.0)) why << "parameter_tolerance must be >= 0; ";
  if (!(max_seconds > 0.0)) why << "max_seconds must be > 0; ";
  if (max_rounds < 1) why << "max_rounds must be >= 1; ";
  if (!(cost_tolerance >= 0.0)) why << "cost_tolerance must be >= 0; ";
  if (!(cg_eta > 0.0 && cg_eta < 1.0)) why << "cg_eta must be in (0, 1); ";
  if (ceres_block_cells < 1) why << "ceres_block_cells must be >= 1; ";
  const std::string s = why.str();
  if (error) *error = s;
  return s.empty();
}

SolveResult solveContinuous(const SolveInput& input, const SolveOptions& options,
                            const RunContext& run) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throwError(ErrorCode::kBadOptions, "solve: " + why);
  if (!input.grid) throwError(ErrorCode::kBadInput, "solve: no cell grid");
  const CellGrid& grid = *input.grid;
  const size_t n = grid.size();
  if (!input.free.empty() && input.free.size() != n)
    throwError(ErrorCode::kBadInput, "solve: `free` must have one entry per cell");
  if (!input.tau_init.empty() && input.tau_init.size() != n)
    throwError(ErrorCode::kBadInput, "solve: `tau_init` must have one entry per cell");
  const bool have_fixed = !input.fixed.off.empty();
  if (have_fixed && input.fixed.off.size() != n)
    throwError(ErrorCode::kBadInput, "solve: `fixed.off` must have one entry per cell");
  if (!(input.body.v > 0.0)) throwError(ErrorCode::kBadInput, "solve: body volume <= 0");

  auto isFree = [&](size_t c) { return input.free.empty() || input.free[c] != 0; };

  // Base = body - exact voids of the fixed cells (about the body's com for precision).
  const Eigen::Vector3d ref = input.body.centreOfMass();
  Moments base_rel = shiftMoments(input.body, Eigen::Vector3d::Zero(), ref);
  std::vector<Ijk> free_cells;
  std::vector<size_t> free_ids;
  for (size_t c = 0; c < n; ++c) {
    if (isFree(c)) {
      free_cells.push_back(grid.cells[c]);
      free_ids.push_back(c);
    } else if (have_fixed) {
      // Print model: with the perimeters of its face neighbours as they are in `fixed`.
      std::array<const FaceOffsets*, 6> nb{};
      for (int k = 0; k < 6; ++k) {
        Ijk d = grid.cells[c];
        d[k / 2] += (k & 1) ? 1 : -1;
        const int32_t id = grid.find(d);
        nb[size_t(k)] = id >= 0 ? &input.fixed.off[size_t(id)] : nullptr;
      }
      base_rel -= removedMoments(grid.geom, grid.cells[c], input.fixed.off[c], nb, input.print, ref);
    }
  }
  const Moments base = shiftMoments(base_rel, ref, Eigen::Vector3d::Zero());
  if (!(base.v > 0.0)) throwError(ErrorCode::kBadInput, "solve: volume after fixed voids <= 0");

  const bool low_rank = options.method == SolveMethod::kLowRank ||
                        (options.method == SolveMethod::kAuto && n >= options.low_rank_min_cells);
  UniformTauObjective objective(options.objective, grid.geom, base, free_cells, input.print);
  if (!low_rank) objective.setSumBlock(0);  // Ceres: serial sums in cell order
  const size_t m = free_cells.size();
  std::vector<double> x(m);
  for (size_t i = 0; i < m; ++i) {
    const double t = input.tau_init.empty() ? options.tau_start : input.tau_init[free_ids[i]];
    x[i] = std::clamp(std::isfinite(t) ? t : options.tau_start, 0.0, 0.5);
  }

  SolveResult result;
  result.num_free = m;
  std::vector<double> r(objective.numResiduals());
  if (!objective.Evaluate(x.data(), r.data(), nullptr))
    throwError(ErrorCode::kBadInput, "solve: the start point is degenerate (volume or I33 <= 0)");
  double cost0 = 0.0;
  for (double v : r) cost0 += 0.5 * v * v;

  if (m > 0 && low_rank) {
    const LowRankOutcome lr = solveLowRank(objective, options, t0, run, &x);
    result.iterations = lr.iterations;
    result.rounds = 1;
    result.converged = lr.converged;
    result.message = lr.message;
    result.stopped_early = lr.stopped_early;
    std::vector<double> jac(size_t(objective.numResiduals()) * m);
    objective.Evaluate(x.data(), r.data(), jac.data());
    result.projected_gradient = projectedGradientOf(x, r, jac);
  } else if (m > 0) {
    ceres::Problem::Options popt;
    popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // `manifolds` below owns them
    // Blocks are distinct, valid pointers by construction: skip Ceres' O(n log n) checks.
    popt.disable_all_safety_checks = true;
    ceres::Problem problem(popt);
    // Parameter blocks of bc consecutive free cells (solve.h, ceres_block_cells).
    const size_t bc = static_cast<size_t>(options.ceres_block_cells);
    const size_t num_blocks = (m + bc - 1) / bc;
    auto blockSize = [&](size_t b) { return std::min(bc, m - b * bc); };
    std::vector<double*> blocks(num_blocks);
    for (size_t b = 0; b < num_blocks; ++b) blocks[b] = &x[b * bc];
    problem.AddResidualBlock(new UniformTauCost(&objective, bc), nullptr, blocks);
    for (size_t b = 0; b < num_blocks; ++b) {
      for (size_t j = 0; j < blockSize(b); ++j) {
        problem.SetParameterLowerBound(blocks[b], int(j), 0.0);
        problem.SetParameterUpperBound(blocks[b], int(j), 0.5);
      }
    }
    // Manifolds holding part of a block (active-set rounds); kept until the problem is gone.
    std::vector<std::unique_ptr<ceres::Manifold>> manifolds;
    ceres::Solver::Options sopt;
    sopt.linear_solver_type = ceres::CGNR;
    sopt.preconditioner_type =
        options.ceres_identity_preconditioner ? ceres::IDENTITY : ceres::JACOBI;
    sopt.num_threads = options.num_threads;
    sopt.eta = options.cg_eta;
    sopt.max_num_iterations = options.max_iterations;
    sopt.function_tolerance = options.function_tolerance;
    sopt.gradient_tolerance = options.gradient_tolerance;
    sopt.parameter_tolerance = options.parameter_tolerance;
    sopt.max_solver_time_in_seconds = options.max_seconds;
    sopt.logging_type = ceres::SILENT;
    sopt.minimizer_progress_to_stdout = false;
    CostBelow cost_below(options.cost_tolerance);
    if (options.cost_tolerance > 0.0) sopt.callbacks.push_back(&cost_below);
    CancelIterationCallback cancel_cb(run);
    sopt.callbacks.push_back(&cancel_cb);
    // Progress: the iterations of the first round are a bound (later rounds are short).
    WorkMeter meter(run, "solve", "iterations", options.max_iterations, true);
    CountIterations count_cb(&meter);
    sopt.callbacks.push_back(&count_cb);
    std::string ceres_error;
    if (!sopt.IsValid(&ceres_error))
      throwError(ErrorCode::kInternal, "solve: ceres options: " + ceres_error);
    // Active-set rounds (see solve.h): Ceres projects LM steps onto the bounds, which stalls
    // (tiny steps, "parameter tolerance") when many cells press against tau = 0. Between
    // rounds, cells at the lower bound whose gradient points outward are held constant.
    std::vector<double> jac(size_t(objective.numResiduals()) * m), grad(m);
    auto projectedGradient = [&]() {
      objective.Evaluate(x.data(), r.data(), jac.data());
      return projectedGradientOf(x, r, jac, &grad);
    };
    double cost_before = cost0;
    std::vector<uint8_t> held(m, 0);
    std::vector<double> saved;
    std::vector<int> held_in_block;
    for (int round = 0; round < options.max_rounds; ++round) {
      if (round > 0) {
        size_t num_variable = 0;
        for (size_t b = 0; b < num_blocks; ++b) {
          const size_t size_b = blockSize(b);
          bool changed = false;
          held_in_block.clear();
          for (size_t i = b * bc; i < b * bc + size_b; ++i) {
            // At tau = 1/2 the gradient is exactly 0 (w = 0): such cells cannot move either.
            const bool hold = (x[i] <= 0.0 && grad[i] > 0.0) || (x[i] >= 0.5 && grad[i] == 0.0);
            changed |= hold != (held[i] != 0);
            held[i] = hold;
            num_variable += !hold;
            if (hold) held_in_block.push_back(int(i - b * bc));
          }
          if (!changed) continue;
          // Every cell held: the block is constant; some: a SubsetManifold holds them.
          if (held_in_block.size() == size_b) {
            problem.SetManifold(blocks[b], nullptr);
            problem.SetParameterBlockConstant(blocks[b]);
            continue;
          }
          problem.SetParameterBlockVariable(blocks[b]);
          if (held_in_block.empty()) {
            problem.SetManifold(blocks[b], nullptr);
          } else {
            manifolds.push_back(
                std::make_unique<ceres::SubsetManifold>(int(size_b), held_in_block));
            problem.SetManifold(blocks[b], manifolds.back().get());
          }
        }
        if (num_variable == 0) break;
      }
      const double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (round > 0 && elapsed >= options.max_seconds) break;
      sopt.max_solver_time_in_seconds = std::max(1e-3, options.max_seconds - elapsed);
      saved = x;
      ceres::Solver::Summary summary;
      ceres::Solve(sopt, &problem, &summary);
      run.throwIfCancelled();
      result.rounds = round + 1;
      result.brief_report = summary.BriefReport();
      result.message = summary.message;
      result.converged = summary.termination_type == ceres::CONVERGENCE ||
                         summary.termination_type == ceres::USER_SUCCESS;
      if (!result.converged) result.stopped_early = ceresStoppedEarly(summary, options);
      result.iterations += std::max(0, static_cast<int>(summary.iterations.size()) - 1);
      if (!summary.IsSolutionUsable()) {
        // E.g. too many consecutive invalid steps: keep the better of the start of this round
        // and what Ceres left behind, report not converged.
        std::vector<double> rs(r.size());
        double c_new = std::numeric_limits<double>::infinity();
        if (objective.Evaluate(x.data(), rs.data(), nullptr)) {
          c_new = 0.0;
          for (double v : rs) c_new += 0.5 * v * v;
        }
        if (!(c_new <= cost_before)) x = saved;
        result.converged = false;
        result.projected_gradient = projectedGradient();
        break;
      }
      result.projected_gradient = projectedGradient();
      const double cost = summary.final_cost;
      if (cost <= options.cost_tolerance) break;
      if (result.projected_gradient <= options.gradient_tolerance) break;
      if (!result.converged) break;  // iteration/time limit: do not restart
      if (cost_before - cost <= options.function_tolerance * cost_before) break;
      cost_before = cost;
    }
  } else {
    result.brief_report = "no free cells";
    result.converged = true;
  }

  // Final state, evaluated by us (identical model to what Ceres minimised).
  if (!objective.Evaluate(x.data(), r.data(), nullptr))
    throwError(ErrorCode::kInternal, "solve: the result is degenerate");
  double cost1 = 0.0;
  for (double v : r) cost1 += 0.5 * v * v;
  result.initial_cost = cost0;
  result.final_cost = cost1;
  if (m > 0 && low_rank) {
    std::ostringstream rep;
    rep << "low-rank LM: " << result.iterations << " iterations, cost " << cost0 << " -> "
        << cost1 << ", " << result.message;
    result.brief_report = rep.str();
  }
  const Moments final_m = objective.moments(x.data());
  result.com = final_m.centreOfMass();
  result.distance_mm = options.objective->distanceMm(final_m);

  result.structure.grid = input.grid;
  result.structure.off.resize(n);
  result.tau.resize(n);
  for (size_t c = 0; c < n; ++c) {
    const FaceOffsets solid{0.5, 0.5, 0.5, 0.5, 0.5, 0.5};
    result.structure.off[c] = have_fixed ? input.fixed.off[c] : solid;
    result.tau[c] = meanOffset(result.structure.off[c]);
  }
  for (size_t i = 0; i < m; ++i) {
    result.tau[free_ids[i]] = x[i];
    result.structure.setUniform(free_ids[i], x[i]);
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace sfcarve
