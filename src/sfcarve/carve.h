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

#include "sfcarve/body.h"
#include "sfcarve/dither.h"
#include "sfcarve/objectives.h"
#include "sfcarve/prepare.h"
#include "sfcarve/refine.h"
#include "sfcarve/structure.h"
#include "sfcarve/voids.h"

namespace sfcarve {

// Void options with samples_per_cell 0: carve picks autoSamplesPerCell(tau_min) (voids.h).
inline VoidMeshOptions autoVoidOptions() {
  VoidMeshOptions v;
  v.samples_per_cell = 0;
  return v;
}

struct CarveOptions {
  Goal goal = Goal::kStand;
  std::optional<Eigen::Vector2d> target;  // stand: world xy mm; default the contact centroid
  double contact_eps_mm = 0.1;            // height band above the lowest z that touches ground
  // Stand goal: reached only when the centre of mass is at least this far inside the support
  // polygon, mm (a centre of mass 0.1 mm inside tips over on a real printed base).
  double min_margin_mm = 1.0;
  double t_min_mm = 0.25;                 // minimum printable wall, perpendicular, mm
  int max_iterations = 5;                 // carve iterations (solve + dither), >= 1
  double tau_start = 0.45;                // solver start, lattice units, in (0, 0.5)
  int solver_iterations = 200;            // Ceres iterations per solve
  int num_threads = 1;                    // Ceres threads (TBB is set by the caller)
  double w_spin = 1.0, w_com = 1.0, w_axis = 1.0;  // spin weights (objectives.h)
  double min_void_samples = 2.0;          // voids narrower than this many samples are rounded
  VoidMeshOptions voids = autoVoidOptions();  // samples_per_cell 0 = autoSamplesPerCell()
  bool refine = true;                     // post-dither refinement (refine.h); --no-refine
  int refine_max_passes = 30;             // RefineOptions::max_passes
  bool IsValid(std::string* error) const;
};

// One row of the paper's table 2: distance (mm) from the target to the centre of mass, and
// the Ceres-convention energy 0.5 |r|^2, for each stage.
struct StageFigure {
  double distance_mm = 0.0;
  double energy = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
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
  double solve_seconds = 0.0, dither_seconds = 0.0, refine_seconds = 0.0;
};

struct CarveResult {
  ContactRegion contact;
  Eigen::Vector2d target = Eigen::Vector2d::Zero();    // stand target / spin point xy, mm
  Eigen::Vector3d spin_point = Eigen::Vector3d::Zero();
  std::vector<IterationRecord> iterations;
  StageFigure input, idealized, naive, dithered;  // table 2 (dithered = the final result)
  bool used_naive = false;       // the naive structure was better and is the result
  Structure structure;           // the final printable structure
  size_t snapped_small_voids = 0;
  int samples_per_cell = 0;      // N used for the voids
  bool support_free = false;     // isSupportFree(structure), checked independently
  Moments predicted;             // exact model: body - hollow boxes, world mm
  double margin_mm = 0.0;        // signed distance of the predicted com to the support polygon
  bool goal_reached = false;     // stand: margin >= CarveOptions::min_margin_mm
  VoidMeshResult voids;          // grid + inward void surfaces
  TriMesh mesh;                  // outer surface + void surfaces: the printable mesh
  Moments measured;              // moments of `mesh` (divergence theorem)
  double com_difference_mm = 0.0;   // |predicted com - measured com|
  double measured_margin_mm = 0.0;  // margin of the measured com
  double void_volume_mm3 = 0.0;     // predicted
  double mass_saved = 0.0;          // void volume / body volume
  double solve_seconds = 0.0, dither_seconds = 0.0, mesh_seconds = 0.0, total_seconds = 0.0;
  double refine_seconds = 0.0;  // all refine() calls
};

using ProgressCallback = std::function<void(const std::string& message)>;

// Runs the loop and the void meshing on a prepared model. Throws Error(kBadOptions).
CarveResult carve(const PrepareResult& model, const CarveOptions& options,
                  const ProgressCallback& progress = nullptr);

}  // namespace sfcarve
