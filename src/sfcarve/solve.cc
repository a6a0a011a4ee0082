#include "sfcarve/solve.h"

#include <ceres/ceres.h>
#define SFCARVE_CANCEL_CERES
#include "sfcarve/cancel_hooks.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "sfcarve/error.h"
#include "sfcarve/integrals.h"
#include "sfcarve/print_model.h"
#include "sfcarve/progress.h"

namespace sfcarve {

namespace {

// One residual block over every free cell: parameter block i is the tau of free cell i.
class UniformTauCost final : public ceres::CostFunction {
 public:
  explicit UniformTauCost(const UniformTauObjective* objective) : objective_(objective) {
    set_num_residuals(objective->numResiduals());
    mutable_parameter_block_sizes()->assign(objective->numCells(), 1);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    return objective_->Evaluate(parameters, residuals, jacobians);
  }

 private:
  const UniformTauObjective* objective_;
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

// Counts solver iterations on a WorkMeter (progress.h).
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

}  // namespace

bool SolveOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  std::string spec_error;
  if (!objective().IsValid(&spec_error)) why << spec_error;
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
  const std::string s = why.str();
  if (error) *error = s;
  return s.empty();
}

ObjectiveSpec SolveOptions::objective() const {
  ObjectiveSpec spec;
  spec.goal = goal;
  spec.target = target;
  spec.spin_point = spin_point;
  spec.spin_axis = spin_axis;
  spec.w_spin = w_spin;
  spec.w_com = w_com;
  spec.w_axis = w_axis;
  return spec;
}

SolveResult solveContinuous(const SolveInput& input, const SolveOptions& options) {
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

  const UniformTauObjective objective(options.objective(), grid.geom, base, free_cells,
                                      input.print);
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

  if (m > 0) {
    ceres::Problem::Options popt;
    popt.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    // Blocks are distinct, valid pointers by construction: skip Ceres' O(n log n) checks.
    popt.disable_all_safety_checks = true;
    ceres::Problem problem(popt);
    std::vector<double*> blocks(m);
    for (size_t i = 0; i < m; ++i) blocks[i] = &x[i];
    problem.AddResidualBlock(new UniformTauCost(&objective), nullptr, blocks);
    for (size_t i = 0; i < m; ++i) {
      problem.SetParameterLowerBound(&x[i], 0, 0.0);
      problem.SetParameterUpperBound(&x[i], 0, 0.5);
    }
    ceres::Solver::Options sopt;
    sopt.linear_solver_type = ceres::CGNR;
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
    CancelIterationCallback cancel_cb;
    sopt.callbacks.push_back(&cancel_cb);
    // Progress: the iterations of the first round are a bound (later rounds are short).
    WorkMeter meter("solve", "iterations", options.max_iterations, true);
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
      double worst = 0.0;
      for (size_t i = 0; i < m; ++i) {
        double g = 0.0;
        for (int k = 0; k < objective.numResiduals(); ++k)
          g += jac[i * objective.numResiduals() + k] * r[k];
        grad[i] = g;
        const double v = x[i] <= 0.0   ? std::max(0.0, -g)
                         : x[i] >= 0.5 ? std::max(0.0, g)
                                       : std::abs(g);
        worst = std::max(worst, v);
      }
      return worst;
    };
    double cost_before = cost0;
    std::vector<uint8_t> held(m, 0);
    std::vector<double> saved;
    for (int round = 0; round < options.max_rounds; ++round) {
      if (round > 0) {
        size_t num_variable = 0;
        for (size_t i = 0; i < m; ++i) {
          // At tau = 1/2 the gradient is exactly 0 (w = 0): such cells cannot move either.
          const bool hold = (x[i] <= 0.0 && grad[i] > 0.0) || (x[i] >= 0.5 && grad[i] == 0.0);
          if (hold && !held[i]) problem.SetParameterBlockConstant(&x[i]);
          if (!hold && held[i]) problem.SetParameterBlockVariable(&x[i]);
          held[i] = hold;
          num_variable += !hold;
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
      throwIfCancelled();
      result.rounds = round + 1;
      result.brief_report = summary.BriefReport();
      result.message = summary.message;
      result.converged = summary.termination_type == ceres::CONVERGENCE ||
                         summary.termination_type == ceres::USER_SUCCESS;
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
  const Moments final_m = objective.moments(x.data());
  result.com = final_m.centreOfMass();
  result.distance_mm = isSpinGoal(options.goal)
                           ? comAxisDistance(final_m, options.spin_point, options.spin_axis)
                           : (result.com.head<2>() - options.target).norm();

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
