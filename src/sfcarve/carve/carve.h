// The carve loop (docs/method.md section 12): continuous solve <-> ghost dithering, then void
// meshing. The outputs (one printable mesh, a .vdb of grids, a JSON report) are written by report.h.
//
// Iteration scheme (a deliberate, documented variant of the paper's compensation term):
//   iteration 1: every carvable cell is a variable (uniform tau, start tau_start). The result is
//     the "idealized" optimum (not printable); "naive" assigns tau_min to every ghost wall.
//   dither: ghost cells are dithered (dither.h) with the memory of the previous cavities.
//   iteration n > 1: cells inside a cavity are FIXED with their exact per-face walls (so the
//     solve sees the exact contribution of already-dithered cells); every other cell is free
//     again, warm-started from its previous tau. Fixed cavity cells enter the next dithering
//     with tau = 0, so their cavities are kept and may grow.
//   stop: when the dithered structure does not change, or after max_iterations.
//   The printable result is the dithered structure of lowest energy over all iterations, and
//   never worse than the naive one (the naive structure is printable too and is used, with a
//   note, in the unlikely case it is better).
//   Voids too small to mesh (box narrower than min_void_samples samples on some axis) are made
//   solid before the energy of a dithered structure is evaluated, so every reported figure is
//   that of the structure that is meshed.
//   refine (refine.h, on by default): after dithering and snapping, a deterministic local search
//   opens/closes faces, solidifies/hollows cells and thins walls while the exact energy
//   decreases and the support rule holds; it keeps every box it touches at least min_void_samples
//   wide (then snapping runs again and is a no-op on refined cells). The cavity bookkeeping for
//   the next iteration is recomputed from the refined structure. So the "dithered" figure of
//   table 2 is that of the dithered + refined structure (IterationRecord::unrefined keeps the
//   figure before refining).
#pragma once
#include <algorithm>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/core/run_context.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/optimize/dither.h"
#include "sfcarve/goals/goal.h"
#include "sfcarve/goals/objective.h"
#include "sfcarve/goals/stand.h"
#include "sfcarve/model/prepare.h"
#include "sfcarve/print/print_body.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/print/print_settings.h"
#include "sfcarve/optimize/refine.h"
#include "sfcarve/lattice/structure.h"
#include "sfcarve/voids/voids.h"

namespace sfcarve {

// Void options with samples_per_cell 0: carve picks autoSamplesPerCell(tau_min) (voids.h).
inline VoidMeshOptions autoVoidOptions() {
  VoidMeshOptions v;
  v.samples_per_cell = 0;
  return v;
}

struct CarveOptions {
  // What to reach (goal.h): StandGoal (default), SpinGoal, YoyoGoal, ... with its own options.
  GoalPtr goal = std::make_shared<StandGoal>();
  // The ground contact is the section a slicer prints as the first layer (body.h, section rule):
  // at half the first layer's height above the lowest z (print.first_layer_height_mm:
  // PrusaSlicer's default 0.35 mm gives 0.175 mm), or at contact_eps_mm when that is >= 0
  // (--contact-eps).
  double contact_eps_mm = -1;             // < 0: print.first_layer_height_mm / 2
  double contactHeightMm() const {
    return contact_eps_mm >= 0 ? contact_eps_mm : print.contactHeightMm();
  }
  ContactOptions contactOptions() const { return ContactOptions{contactHeightMm(), true}; }
  double t_min_mm = 0.25;                 // minimum printable wall, perpendicular, mm
  int max_iterations = 5;                 // carve iterations (solve + dither), >= 1
  double tau_start = 0.45;                // solver start, lattice units, in (0, 0.5)
  int solver_iterations = 200;            // Ceres iterations per solve
  int num_threads = 1;                    // Ceres threads (TBB is set by the caller)
  double min_void_samples = 2.0;          // voids narrower than this many samples are rounded
  VoidMeshOptions voids = autoVoidOptions();  // samples_per_cell 0 = autoSamplesPerCell()
  bool refine = true;                     // post-dither refinement (refine.h); --no-refine
  int refine_max_passes = 30;             // RefineOptions::max_passes
  // How the model will be printed (print_model.h). infill_fraction 1 (default) = solid: the
  // model of the paper, outputs as before. < 1: every moment, energy and reported prediction is
  // that of the print as sliced (perimeters around every void, skins, sparse infill); the
  // prepared model's shell should be >= minShellForPrintMm (the CLI raises it).
  PrintSettings print;
  std::vector<std::string> print_notes;   // adjustments made for the print model (report)
  bool IsValid(std::string* error) const;
};

// One row of the paper's table 2: distance (mm) from the target to the centre of mass, and
// the Ceres-convention energy 0.5 |r|^2, for each stage.
// distance_mm is Objective::distanceMm (spin / yoyo: the distance of the com from the spin
// axis); the goal derives its own figures (table 3 for spin / yoyo) from `moments`.
struct StageFigure {
  double distance_mm = 0.0;
  double energy = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Moments moments;  // world mm
};

struct IterationRecord {
  int iteration = 0;
  size_t free_cells = 0;
  StageFigure continuous;  // after the solve (idealized for iteration 1)
  StageFigure dithered;    // after dithering (+ small-void snapping) and refining
  StageFigure unrefined;   // after dithering (+ small-void snapping), before refining
  bool refined = false;    // refine ran (CarveOptions::refine)
  RefineResult refine;     // moves tried/accepted per kind, energies, seconds
  int64_t ghosts = 0, cavities = 0, opened_faces = 0, refused = 0;
  size_t changed_cells = 0;  // cells whose offsets differ from the previous dithered result
  int solver_iterations = 0;
  std::string solver_stopped_early;  // SolveResult::stopped_early ("" = converged)
  double solve_seconds = 0.0, dither_seconds = 0.0, refine_seconds = 0.0;
};

// Every position in CarveResult (contact, target, spin point, coms, moments, mesh, grids) is in
// the model frame of the prepared model (prepare.h): add PrepareResult::origin_mm for the
// input frame (report.h does).
struct CarveResult {
  ContactRegion contact;
  ObjectivePtr objective;  // the goal resolved on the model (CarveOptions::goal)
  Eigen::Vector2d target = Eigen::Vector2d::Zero();  // objective->anchor() xy: target / spin point
  std::vector<IterationRecord> iterations;
  StageFigure input, idealized, naive, dithered;  // table 2 (dithered = the final result)
  bool used_naive = false;       // the naive structure was better and is the result
  bool used_uncarved = false;    // stand: every cell solid (the carves stood worse)
  Structure structure;           // the final printable structure
  size_t snapped_small_voids = 0;
  int samples_per_cell = 0;      // N used for the voids
  bool support_free = false;     // isSupportFree(structure), checked independently
  Moments predicted;             // exact model: body - hollow boxes, world mm (print model:
                                 // uncarved print - removed moments, print_model.h)
  PrintSettings print;           // options.print: what the prediction assumes (3MF carries it)
  PrintModel print_model;        // the model used (solid unless options.print is sparse)
  PrintBodyResult print_body;    // uncarved print (only when the model is not solid)
  Moments solid_predicted;       // body - hollow boxes (= predicted when solid), world mm
  double margin_mm = 0.0;        // signed distance of the predicted com to the support polygon
  // Goal::check of the result (stand: margin >= StandGoal::min_margin_mm; spin / yoyo: the
  // figures of `measured`, or of `predicted` with a sparse-infill print model: the mesh is solid).
  bool goal_reached = false;
  std::string goal_message;      // why the goal was missed (empty when reached)
  GoalPolish polish;             // the goal's polish of the best structure (spin / yoyo)
  RefineResult polish_refine;    // the refine() of the polish, when it ran
  VoidMeshResult voids;          // grid + inward void surfaces
  TriMesh mesh;                  // outer surface + void surfaces: the printable mesh
  Moments measured;              // moments of `mesh` (divergence theorem)
  double com_difference_mm = 0.0;   // |solid_predicted com - measured com| (the mesh is solid)
  double measured_margin_mm = 0.0;  // margin of the measured com
  double void_volume_mm3 = 0.0;     // predicted
  double mass_saved = 0.0;          // void volume / body volume (print model: printed volume
                                    // saved / uncarved print volume)
  double solve_seconds = 0.0, dither_seconds = 0.0, mesh_seconds = 0.0, total_seconds = 0.0;
  double refine_seconds = 0.0;  // all refine() calls
};

// Runs the loop and the void meshing on a prepared model. Throws Error(kBadOptions). `run` is
// passed to every stage (solve, dither, refine, voids): polled for a cancel, told a stage line
// per step ("iteration 1: dithering", ...) and the stages' work counts.
CarveResult carve(const PrepareResult& model, const CarveOptions& options,
                  const RunContext& run = RunContext());

// The figures a goal reports and summarises (goal.h), positions shifted by `origin_mm` (model
// frame -> input frame) when the goal writes them.
GoalReport goalReport(const CarveResult& result,
                      const Eigen::Vector3d& origin_mm = Eigen::Vector3d::Zero());

}  // namespace sfcarve
