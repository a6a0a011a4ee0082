// The continuous solve (docs/method.md section 7): bounded least squares over one variable per
// free cell with the exact Jacobians of UniformTauObjective (objective.h); by default the
// low-rank LM solver of this module, optionally Ceres (SolveMethod below).
//
// Variables: tau_i in [0, 1/2] (LATTICE units), the uniform hollow-box offset of free cell i
// (0 = empty cell, 1/2 = solid). Fixed cells contribute their exact per-face hollow boxes.
// Costs are Ceres costs: 0.5 * |r|^2 with r the residuals of objective.h (stand: mm, so
// cost = 0.5 * distance^2 in mm^2).
//
// Starting point: tau = 1/2 is a stationary point (d/dtau (1-2tau)^3 = 0), so a fully solid
// start has zero gradient and the solver stops at once (converged, nothing carved). Hence
// tau_start must be < 1/2 (default 0.45); explicit tau_init values are used as given (clamped
// into [0, 1/2]) — a caller passing 1/2 everywhere gets that stationary point back.
#pragma once
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/goals/objective.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

// How the bounded least-squares problem is solved (docs/method.md section 7).
//   kLowRank: the solver of this module. Levenberg-Marquardt in the Euclidean metric with exact
//     steps: the residual has only 2 (stand) or 7 (spin) components, so the LM system is solved
//     through its k x k dual (M + lambda I) y = r, M = J_F J_F^T over the free cells F, step
//     delta_F = -J_F^T y. Bounds: an active set per iteration (cells at tau = 0 whose gradient
//     points outward, and cells at 1/2, are held) plus, within a step, cells whose step leaves
//     [0, 1/2] are clamped to the bound and the k x k system re-solved for the rest (up to
//     32 times). Every pass over the cells runs on fixed blocks of cells
//     (TBB-parallel) whose partial sums are added in block order: the result does not depend
//     on the thread count.
//   kCeres: Ceres' bounded LM with CGNR (one residual block; one parameter block per cell, or
//     per ceres_block_cells cells), with the active-set rounds described at max_rounds. Serial
//     inside Ceres (one residual block), and its per-parameter-block overhead dominates at
//     10^4 cells and more with one block per cell.
//   kAuto: kLowRank when the grid has at least low_rank_min_cells cells, else kCeres (whose
//     results on the smaller grids of the samples the earlier outputs were made with).
enum class SolveMethod { kAuto, kLowRank, kCeres };

struct SolveOptions {
  SolveMethod method = SolveMethod::kAuto;
  size_t low_rank_min_cells = 100000;  // kAuto: grid cells (free or fixed) from which kLowRank
  // What to optimise (objective.h; e.g. StandObjective, SpinObjective), in the world frame of
  // the input's body. Required.
  ObjectivePtr objective;
  double tau_start = 0.45;             // start for free cells without tau_init; in [0, 0.5)
  int max_iterations = 100;            // LM iterations (Ceres max_num_iterations), >= 1
  // kCeres: Ceres num_threads, >= 1. kLowRank uses TBB (the caller's tbb::global_control /
  // arena), whose thread count does not change the result.
  int num_threads = 1;
  double function_tolerance = 1e-12;   // Ceres: relative cost decrease, > 0
  double gradient_tolerance = 1e-14;   // Ceres: max-norm of the projected gradient, >= 0
  double parameter_tolerance = 1e-10;  // Ceres: relative step size, >= 0
  // Absolute: stop as soon as the cost 0.5 |r|^2 is <= cost_tolerance (0 = off). Stand: mm^2,
  // 1e-14 <=> 1.4e-7 mm from the target. Ceres reports USER_SUCCESS then.
  double cost_tolerance = 1e-14;
  double max_seconds = 1e9;  // time limit of the solve (Ceres: all rounds), seconds, > 0
  // kCeres only. Active-set rounds, >= 1: after a Ceres solve that stopped with a positive
  // projected gradient, cells at tau = 0 whose gradient points outward are held constant (the
  // others released) and Ceres is run again from there, until the projected gradient is <=
  // gradient_tolerance, the cost stops decreasing (function_tolerance) or max_rounds is hit.
  // Needed because Ceres projects LM steps onto the bounds and then stalls with tiny steps
  // when many cells press against tau = 0 (unreachable or nearly unreachable targets).
  int max_rounds = 8;
  // kCeres only. Ceres Solver::Options::eta, in (0, 1) (Ceres' default 0.1): Ceres stops the
  // CG iterations of each LM step's CGNR solve when i * (Q_i - Q_{i-1}) / Q_i < eta (Q = the
  // quadratic model; also at most 500 CG steps). With Jacobi scaling the LM matrix is a
  // multiple of the identity plus J^T J of rank <= 7 (2 stand / 7 spin residuals), so CG
  // converges in a few steps and eta matters little: on bench_solve's stand problem (39,304
  // cells) LM takes 8 iterations at eta 0.1, 1e-3 and 1e-5 and 4 at 1e-8; with an unreachable
  // target 18-19 at every eta.
  double cg_eta = 1e-3;
  // kCeres only, >= 1. Free cells per Ceres parameter block: consecutive free cells (in grid
  // order) share a block of this many coordinates, each with its own bounds; the active-set
  // rounds hold single cells of a block with a ceres::SubsetManifold (a block whose cells are
  // all held: SetParameterBlockConstant). Ceres' work per parameter block (state copies, Plus,
  // evaluation bookkeeping; serial) then runs per block rather than per cell. With the JACOBI
  // preconditioner CGNR's preconditioner becomes block-Jacobi over these blocks, which is a
  // poor one here (the dense block of J^T J is rank <= 7 while the coupling between blocks is
  // left out): use it with ceres_identity_preconditioner. 1 = one block per cell (default).
  int ceres_block_cells = 1;
  // kCeres only. CGNR preconditioner: false = JACOBI (block-Jacobi over the parameter blocks,
  // the diagonal with 1-cell blocks; default), true = IDENTITY (Ceres' Jacobi column scaling
  // still applies). With IDENTITY the result does not depend on ceres_block_cells (up to
  // rounding in Ceres' block products). Measured (docs/performance.md, "Ceres solve below
  // 100k cells"): 16-cell blocks with IDENTITY solve 3-8x faster and reach lower continuous
  // costs on the samples, but their dithered results are up to 5 % further from the target
  // (support margin up to 9 % smaller), so it is off by default.
  bool ceres_identity_preconditioner = false;

  bool IsValid(std::string* error) const;
};

struct SolveInput {
  Moments body;                          // solid body (outer mesh), WORLD moments
  std::shared_ptr<const CellGrid> grid;  // the carvable cells
  // Per grid cell: 1 = variable with uniform tau, 0 = fixed. Empty = every cell is free.
  std::vector<uint8_t> free;
  // Offsets of the FIXED cells (e.g. dithered per-face walls): their exact void is subtracted.
  // Entries of free cells are ignored. Empty `off` (or null grid) = fixed cells are solid.
  Structure fixed;
  // Per grid cell start tau for free cells (entries of fixed cells ignored); empty = tau_start.
  std::vector<double> tau_init;
  // Mass model (print_model.h): with sparse infill `body` is the uncarved print's moments and
  // every cell removes R = V - (1 - f) E. Default: solid (R = V).
  PrintModel print;
};

struct SolveResult {
  // Per grid cell: the solved tau for free cells; for fixed cells the mean of their six
  // offsets (0.5 when solid / `fixed` is empty). Lattice units.
  std::vector<double> tau;
  Structure structure;        // free cells uniform tau, fixed cells their offsets (same grid)
  double initial_cost = 0.0;  // 0.5 |r|^2 at the start
  double final_cost = 0.0;    // 0.5 |r|^2 at the result
  int iterations = 0;         // LM iterations (accepted and rejected steps), all rounds
  int rounds = 0;             // kCeres: Ceres solves run (active-set rounds); kLowRank: 1
  // Max-norm of the projected gradient of the cost wrt tau at the result (KKT residual):
  // 0 at an exact bounded optimum; cells at tau = 1/2 always have gradient 0 (stationary).
  double projected_gradient = 0.0;
  double seconds = 0.0;                           // wall time of solveContinuous (set-up + solve)
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  // centre of mass of the result, world mm
  // Objective::distanceMm of the result (stand: xy distance from the com to the target; spin /
  // yoyo: from the com to the spin axis).
  double distance_mm = 0.0;
  size_t num_free = 0;       // number of variables
  std::string brief_report;  // one line: method, iterations, costs (Ceres: BriefReport())
  std::string message;       // why it stopped
  // A tolerance was met (Ceres: the last round reported CONVERGENCE or USER_SUCCESS); false
  // when an iteration or time limit stopped the solve. A converged
  // solve may sit at a positive distance (unreachable target: the best point within the bounds);
  // check distance_mm / final_cost for the goal itself.
  bool converged = false;
  // Empty when converged; otherwise why the solve stopped early, in plain words (the carve
  // report and summary say it): "the iteration limit (200) was reached", "the time limit (5 s)
  // was reached", "no step lowered the cost (5 invalid steps in a row)", "the model became
  // degenerate", or "the solver stopped without converging: ..." with Ceres' reason.
  std::string stopped_early;
};

// Runs the bounded continuous solve. Throws Error(kBadOptions) for invalid options and
// Error(kBadInput) for inconsistent input (sizes, null grid, non-positive volume).
// Deterministic: the same input and options give the same tau (also across num_threads; see
// the test for the checked tolerance). `run`: polled for a cancel once per iteration (Ceres:
// through an IterationCallback), solver iterations counted on a WorkMeter. Ceres logs nothing
// (Solver::Options::logging_type SILENT; what glog itself prints is the caller's to set).
SolveResult solveContinuous(const SolveInput& input, const SolveOptions& options,
                            const RunContext& run = RunContext());

}  // namespace sfcarve
