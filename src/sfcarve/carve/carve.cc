#include "sfcarve/carve/carve.h"

#include <tbb/parallel_invoke.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/print/print_body.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/optimize/solve.h"
#include "sfcarve/lattice/support.h"

namespace sfcarve {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

StageFigure figureOf(const Moments& m, const Objective& objective) {
  StageFigure f;
  f.com = m.centreOfMass();
  f.distance_mm = objective.distanceMm(m);
  f.energy = energy(m, objective);
  f.moments = m;
  return f;
}

size_t countChanged(const Structure& a, const Structure& b) {
  if (a.off.size() != b.off.size()) return a.off.size();
  size_t n = 0;
  for (size_t c = 0; c < a.off.size(); ++c) n += a.off[c] != b.off[c];
  return n;
}

}  // namespace

bool CarveOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(t_min_mm > 0) || !std::isfinite(t_min_mm)) return fail("CarveOptions::t_min_mm must be > 0 mm");
  if (!std::isfinite(contact_eps_mm)) return fail("CarveOptions::contact_eps_mm must be >= 0 mm");
  if (max_iterations < 1) return fail("CarveOptions::max_iterations must be >= 1");
  if (!(tau_start > 0 && tau_start < 0.5)) return fail("tau_start must be in (0, 0.5)");
  if (solver_iterations < 1) return fail("solver iterations must be >= 1");
  if (refine_max_passes < 1) return fail("refine_max_passes must be >= 1");
  if (num_threads < 1) return fail("threads must be >= 1");
  if (!(min_void_samples >= 0)) return fail("min_void_samples must be >= 0");
  if (!print.IsValid(error)) return false;
  if (!goal) return fail("CarveOptions::goal: no goal given");
  if (!goal->IsValid(error)) return false;
  if (voids.samples_per_cell == 0) {
    VoidMeshOptions v = voids;
    v.samples_per_cell = 4;
    return v.IsValid(error);
  }
  return voids.IsValid(error);
}

CarveResult carve(const PrepareResult& model, const CarveOptions& opt, const RunContext& run) {
  std::string err;
  if (!opt.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  const auto t_total = Clock::now();
  auto say = [&](const std::string& m) {
    run.throwIfCancelled();
    run.progress(m);
  };
  CarveResult r;
  const auto grid = std::const_pointer_cast<const CellGrid>(model.lattice.grid);
  const size_t n = grid->size();
  r.contact = contactRegion(model.outer, opt.contactOptions());
  // The goal's points are in the input frame, the objective's in the model frame (prepare.h).
  GoalModel gm;
  gm.outer = &model.outer;
  gm.contact = r.contact;
  gm.origin_mm = model.origin_mm;
  r.objective = opt.goal->resolve(gm);
  const Objective& objective = *r.objective;
  r.target = objective.anchor().head<2>();

  SolveOptions so;
  so.objective = r.objective;
  so.tau_start = opt.tau_start;
  so.max_iterations = opt.solver_iterations;
  so.num_threads = opt.num_threads;

  const double tau_min = tauMinFromMm(grid->geom, opt.t_min_mm);
  if (!(tau_min < 0.5))
    throwError(ErrorCode::kBadOptions,
               "CarveOptions::t_min_mm is thicker than half a cell: use a larger LatticeOptions::cell_mm",
               "CarveOptions::t_min_mm");
  DitherOptions dopt;
  dopt.tau_min = tau_min;
  VoidMeshOptions vopt = opt.voids;
  if (vopt.samples_per_cell <= 0) {
    vopt.samples_per_cell = autoSamplesPerCell(tau_min);
    // The thinnest walls raise N for the structure (min_width below); the colours without them
    // are meshed at 4 (voids.h, local sample density).
    if (vopt.min_samples_per_cell == 0) vopt.min_samples_per_cell = 4;
  }
  r.samples_per_cell = vopt.samples_per_cell;
  const double min_width = opt.min_void_samples / vopt.samples_per_cell;
  // Mass model: solid (the body, minus voids) or the print as sliced (print_model.h).
  const PrintModel pm = PrintModel::make(opt.print, grid->geom);
  r.print_model = pm;
  r.print = opt.print;
  Moments body = model.body;
  if (!pm.solid()) {
    if (!model.shell.surface)
      throwError(ErrorCode::kBadOptions,
                 "a print model needs the surface level set: prepare the model with keep_surface "
                 "set in its shell options");
    PrintBodyOptions pbo;
    pbo.print = opt.print;
    pbo.ground_z = r.contact.ground_z;
    say("print model: outer perimeters and skins");
    r.print_body = printBody(model.body, *model.shell.surface, pbo);
    body = r.print_body.base;
  }
  auto evaluate = [&](const Structure& s) { return figureOf(body - removedMoments(s, pm), objective); };

  r.input = figureOf(body, objective);
  std::vector<double> tau;
  DitherResult prev;
  bool have_prev = false;
  Structure best;
  double best_energy = std::numeric_limits<double>::infinity();
  StageFigure best_fig;
  RefineHistory refine_history;  // skips a compound round an earlier iteration rejected
  for (int it = 1; it <= opt.max_iterations; ++it) {
    IterationRecord rec;
    rec.iteration = it;
    {
      // The solver's input and result are released before the dithering: at a million cells
      // each holds structure-sized copies (docs/performance.md, memory).
      SolveInput in;
      in.body = body;
      in.grid = grid;
      in.print = pm;
      if (have_prev) {
        in.free.assign(n, 1);
        for (size_t c = 0; c < n; ++c) in.free[c] = prev.cavity[c] < 0;
        in.fixed = prev.structure;
        // Warm start; a cell at exactly 1/2 sits on a stationary point and would never move.
        in.tau_init = tau;
        for (double& t : in.tau_init)
          if (t >= 0.5 - 1e-12) t = opt.tau_start;
      }
      rec.free_cells = have_prev ? size_t(std::count(in.free.begin(), in.free.end(), 1)) : n;
      say("iteration " + std::to_string(it) + ": solving " + std::to_string(rec.free_cells) + " cells");
      SolveResult sr = solveContinuous(in, so, run);
      rec.solve_seconds = sr.seconds;
      rec.solver_iterations = sr.iterations;
      rec.solver_stopped_early = sr.stopped_early;
      r.solve_seconds += sr.seconds;
      rec.continuous = evaluate(sr.structure);
      tau = std::move(sr.tau);
    }
    std::vector<double> dtau = tau;
    if (have_prev)
      for (size_t c = 0; c < n; ++c)
        if (prev.cavity[c] >= 0) dtau[c] = 0.0;  // fixed cavity cells stay open
    say("iteration " + std::to_string(it) + ": dithering");
    // The first iteration also dithers naively (the paper's baseline, table 2): both dithers
    // are serial region growing on the same tau, independent of each other, so they run side
    // by side (the same results as one after the other).
    DitherResult dr;
    if (it == 1) {
      DitherOptions nopt = dopt;
      nopt.naive = true;
      DitherResult nr;
      tbb::parallel_invoke([&] { nr = dither(grid, dtau, nopt, nullptr, run); },
                           [&] { dr = dither(grid, dtau, dopt, nullptr, run); });
      r.idealized = rec.continuous;
      const size_t naive_snapped = snapSmallVoids(&nr.structure, tau_min, min_width);
      r.naive = evaluate(nr.structure);
      if (r.naive.energy < best_energy) {
        best_energy = r.naive.energy;
        best = std::move(nr.structure);  // nr is not used after this
        best_fig = r.naive;
        r.snapped_small_voids = naive_snapped;
        r.used_naive = true;
      }
    } else {
      dr = dither(grid, dtau, dopt, &prev, run);
    }
    std::vector<double>().swap(dtau);
    size_t snapped = snapSmallVoids(&dr.structure, tau_min, min_width);
    rec.dither_seconds = dr.seconds;
    r.dither_seconds += dr.seconds;
    rec.unrefined = evaluate(dr.structure);
    if (opt.refine) {
      say("iteration " + std::to_string(it) + ": refining");
      RefineOptions ro;
      ro.tau_min = tau_min;
      ro.min_void_width = min_width;
      ro.max_passes = opt.refine_max_passes;
      ro.print = pm;
      rec.refine = refine(body, objective, &dr, ro, &refine_history, run);  // also recomputes dr.cavity
      rec.refined = true;
      rec.refine_seconds = rec.refine.seconds;
      r.refine_seconds += rec.refine.seconds;
      // Refined boxes are kept meshable by refine itself; this only rounds what it left alone.
      snapped += snapSmallVoids(&dr.structure, tau_min, min_width);
    }
    rec.dithered = evaluate(dr.structure);
    rec.ghosts = dr.num_ghosts;
    rec.cavities = dr.num_cavities;
    rec.opened_faces = dr.num_opened_faces;
    rec.refused = dr.num_refused;
    rec.changed_cells = have_prev ? countChanged(dr.structure, prev.structure) : n;
    // Prefer a dithered structure over the naive one on ties.
    if (rec.dithered.energy <= best_energy) {
      best_energy = rec.dithered.energy;
      best = dr.structure;
      best_fig = rec.dithered;
      r.snapped_small_voids = snapped;
      r.used_naive = false;
    }
    r.iterations.push_back(rec);
    char buf[160];
    std::snprintf(buf, sizeof buf, "iteration %d: continuous %.4g mm, dithered %.4g mm, %zu cells changed",
                  it, rec.continuous.distance_mm, rec.dithered.distance_mm, rec.changed_cells);
    say(buf);
    const bool unchanged = have_prev && rec.changed_cells == 0;
    prev = std::move(dr);
    have_prev = true;
    if (unchanged) break;
  }
  // Not needed any more: the history's copies of the structure, the last dithering, the
  // continuous solution.
  refine_history = RefineHistory();
  prev = DitherResult();
  std::vector<double>().swap(tau);
  if (opt.refine) {
    // The goal's polish (goal.h; the spin goals: the goal terms alone, spin_objective.h).
    const Moments before = body - removedMoments(best, pm);
    if (const std::optional<PolishPlan> plan = opt.goal->polish(objective, before)) {
      say("goal polish");
      RefineOptions ro;
      ro.tau_min = tau_min;
      ro.min_void_width = min_width;
      ro.max_passes = opt.refine_max_passes;
      ro.print = pm;
      GoalPolish& p = r.polish;
      p.ran = true;
      p.weights = plan->weights;
      p.before = before;
      p.after = before;
      Structure t = best;
      r.polish_refine = refine(body, *plan->objective, &t, ro, nullptr, run);
      p.passes = r.polish_refine.passes;
      p.moves_accepted = r.polish_refine.moves_accepted;
      r.refine_seconds += r.polish_refine.seconds;
      const Moments after = body - removedMoments(t, pm);
      if (opt.goal->keepPolish(objective, before, after)) {
        p.kept = true;
        p.after = after;
        best = std::move(t);
        best_fig = evaluate(best);
        r.used_naive = false;
      }
    }
  }
  if (const auto* stand = dynamic_cast<const StandGoal*>(opt.goal.get())) {
    // Never worse than the uncarved model: a carve that misses the margin and stands worse
    // than the model with every cell solid is replaced by that model.
    const auto margin = [&](const Moments& m) {
      return signedMargin(r.contact.hull, m.centreOfMass().head<2>());
    };
    const double carved = margin(body - removedMoments(best, pm)), solid = margin(body);
    if (carved < stand->options().min_margin_mm && solid > carved) {
      say("the carve stands worse than the uncarved model: nothing is carved");
      best = Structure::uniform(grid, 0.5);
      best_fig = evaluate(best);
      r.used_naive = false;
      r.used_uncarved = true;
    }
  }
  r.structure = std::move(best);
  r.dithered = best_fig;
  r.support_free = isSupportFree(r.structure);
  if (!r.support_free) throwError(ErrorCode::kInternal, "internal error: the carved structure is not support-free");
  const Moments voids = voidMoments(r.structure);
  r.solid_predicted = model.body - voids;
  r.predicted = pm.solid() ? r.solid_predicted : body - removedMoments(r.structure, pm);
  r.void_volume_mm3 = voids.v;
  r.mass_saved = pm.solid() ? voids.v / model.body.v : 1.0 - r.predicted.v / body.v;
  r.margin_mm = signedMargin(r.contact.hull, r.predicted.centreOfMass().head<2>());

  say("meshing voids");
  const auto t_mesh = Clock::now();
  r.voids = meshVoids(r.structure, vopt, run);
  r.mesh = model.outer;
  r.mesh.append(r.voids.mesh);
  r.measured = meshMoments(r.mesh);
  r.com_difference_mm = (r.measured.centreOfMass() - r.solid_predicted.centreOfMass()).norm();
  r.measured_margin_mm = signedMargin(r.contact.hull, r.measured.centreOfMass().head<2>());
  GoalOutcome outcome;
  outcome.predicted = r.predicted;
  outcome.measured = r.measured;
  outcome.print_solid = pm.solid();
  outcome.margin_mm = r.margin_mm;
  const GoalCheck check = opt.goal->check(objective, outcome);
  r.goal_reached = check.reached;
  r.goal_message = check.message;
  r.mesh_seconds = since(t_mesh);
  r.total_seconds = since(t_total);
  return r;
}

GoalReport goalReport(const CarveResult& r, const Eigen::Vector3d& origin_mm) {
  GoalReport g;
  g.input = r.input.moments;
  g.idealized = r.idealized.moments;
  g.naive = r.naive.moments;
  g.dithered = r.dithered.moments;
  g.measured = r.measured;
  g.margin_mm = r.margin_mm;
  g.measured_margin_mm = r.measured_margin_mm;
  g.pointed_bottom = r.contact.pointed();
  g.check.reached = r.goal_reached;
  g.check.message = r.goal_message;
  g.polish = r.polish;
  g.origin_mm = origin_mm;
  return g;
}

}  // namespace sfcarve
