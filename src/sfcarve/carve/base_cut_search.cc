#include "sfcarve/carve/base_cut_search.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "sfcarve/geometry/base_cut.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/optimize/solve.h"

namespace sfcarve {

bool BaseCutSearchOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(max_cut_mm > 0) || !std::isfinite(max_cut_mm)) return fail("BaseCutSearchOptions::max_cut_mm must be > 0 mm");
  if (!(step_mm > 0) || !std::isfinite(step_mm))
    return fail("the base-cut search step must be > 0 mm");
  if (max_carves < 1)
    return fail("the base-cut search needs at least one full carve (max_carves >= 1)");
  return true;
}

double solidMarginAfterCut(const TriMesh& mesh, double depth_mm, const ContactOptions& contact) {
  BaseCutOptions o;
  o.depth_mm = depth_mm;
  const BaseCutResult c = cutBase(mesh, o);
  const ContactRegion cr = contactRegion(c.mesh, contact);
  return signedMargin(cr.hull, meshMoments(c.mesh).centreOfMass().head<2>());
}

double idealizedMargin(const std::string& path, const PrepareOptions& po, const CarveOptions& co,
                       const RunContext& run) {
  PrepareResult m;
  try {
    m = prepare(path, po, run);
  } catch (const Error& e) {
    if (e.code() != ErrorCode::kNothingToCarve) throw;
    return -std::numeric_limits<double>::infinity();
  }
  const ContactRegion c = contactRegion(m.outer, co.contactOptions());
  SolveOptions so;
  GoalModel gm;
  gm.outer = &m.outer;
  gm.contact = c;
  gm.origin_mm = m.origin_mm;
  so.objective = co.goal->resolve(gm);
  so.tau_start = co.tau_start;
  so.max_iterations = co.solver_iterations;
  so.num_threads = co.num_threads;
  SolveInput in;
  in.body = m.body;
  in.grid = std::const_pointer_cast<const CellGrid>(m.lattice.grid);
  const SolveResult sr = solveContinuous(in, so, run);
  const Moments left = m.body - voidMoments(sr.structure);
  return signedMargin(c.hull, left.centreOfMass().head<2>());
}

namespace {

using Clock = std::chrono::steady_clock;

// The model cut at `depth` (idealizedMargin).
double idealizedMarginAt(const std::string& path, PrepareOptions po, const CarveOptions& co,
                         double depth, const RunContext& run) {
  po.base_cut.depth_mm = depth;
  return idealizedMargin(path, po, co, run);
}

// The stand goal's required margin: the search is for the stand goal only.
double requiredMargin(const CarveOptions& co) {
  const auto* stand = dynamic_cast<const StandGoal*>(co.goal.get());
  if (!stand) throwError(ErrorCode::kBadOptions, "the base-cut search is for the stand goal");
  return stand->options().min_margin_mm;
}

void say(const RunContext& run, const char* kind, double d, double margin) {
  if (!run.reportsProgress()) return;
  char b[128];
  std::snprintf(b, sizeof b, "base cut %.3f mm: %s margin %.3f mm", d, kind, margin);
  run.progress(b);
}

}  // namespace

BaseCutSearchResult boundBaseCut(const std::string& path, const PrepareOptions& po,
                                 const CarveOptions& co, const TriMesh& mesh,
                                 const BaseCutSearchOptions& o, const RunContext& run) {
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  const auto t0 = Clock::now();
  BaseCutSearchResult r;
  const double need = requiredMargin(co);
  // 1. Solid scan (cheap): the first depth on the grid of steps that reaches.
  const int steps = int(std::floor(o.max_cut_mm / o.step_mm + 1e-9));
  for (int k = 1; k <= steps; ++k) {
    const double d = k * o.step_mm;
    run.throwIfCancelled();
    double m;
    try {
      m = solidMarginAfterCut(mesh, d, co.contactOptions());
    } catch (const Error& e) {
      if (e.code() != ErrorCode::kNothingToCarve) throw;
      break;  // the cut removes the model
    }
    r.trials.push_back({d, "solid", m, m >= need});
    if (m >= need) {
      r.solid_depth_mm = d;
      say(run, "solid", d, m);
      break;
    }
  }
  // 2. Idealized bisection on (0, hi]: hi is the solid depth (or the maximum).
  double hi = r.solid_depth_mm ? *r.solid_depth_mm : o.max_cut_mm;
  const double m_hi = idealizedMarginAt(path, po, co, hi, run);
  say(run, "idealized", hi, m_hi);
  r.trials.push_back({hi, "idealized", m_hi, m_hi >= need});
  if (m_hi >= need) {
    double lo = 0.0;
    while (hi - lo > 2 * o.step_mm) {
      const double mid = 0.5 * (lo + hi);
      const double m = idealizedMarginAt(path, po, co, mid, run);
      say(run, "idealized", mid, m);
      r.trials.push_back({mid, "idealized", m, m >= need});
      (m >= need ? hi : lo) = mid;
    }
    r.idealized_depth_mm = hi;
  }
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

BaseCutSearchResult searchBaseCut(const std::string& path, const PrepareOptions& po,
                                  const CarveOptions& co, const BaseCutSearchOptions& o,
                                  PrepareResult* model, CarveResult* result,
                                  const RunContext& run) {
  const auto t0 = Clock::now();
  const double need = requiredMargin(co);
  // Uncut first: no cut at all when the carve already reaches.
  PrepareOptions p0 = po;
  p0.base_cut.depth_mm = 0;
  *model = prepare(path, p0, run);
  *result = carve(*model, co, run);
  BaseCutSearchResult r;
  say(run, "carved", 0.0, result->margin_mm);
  if (result->goal_reached) {
    r.trials.push_back({0.0, "carved", result->margin_mm, true});
    r.chosen_depth_mm = 0.0;
    r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return r;
  }
  r = boundBaseCut(path, po, co, model->outer, o, run);
  r.trials.insert(r.trials.begin(), BaseCutTrial{0.0, "carved", result->margin_mm, false});
  double best_margin = result->margin_mm;
  // Full carves upwards from the idealized bound, towards the solid depth.
  double d = r.idealized_depth_mm ? *r.idealized_depth_mm : o.max_cut_mm;
  const double top = r.solid_depth_mm ? *r.solid_depth_mm : o.max_cut_mm;
  std::optional<double> prev_d, prev_m;  // the previous carve's depth and margin
  for (int k = 0; k < o.max_carves; ++k) {
    PrepareOptions pc = po;
    pc.base_cut.depth_mm = d;
    PrepareResult m;
    CarveResult c;
    try {
      m = prepare(path, pc, run);
      c = carve(m, co, run);
    } catch (const Error& e) {
      if (e.code() != ErrorCode::kNothingToCarve) throw;
      break;  // nothing left to carve at this depth (or above)
    }
    say(run, "carved", d, c.margin_mm);
    r.trials.push_back({d, "carved", c.margin_mm, c.goal_reached});
    const bool better = c.margin_mm > best_margin;
    if (c.goal_reached || better) {
      best_margin = std::max(best_margin, c.margin_mm);
      *model = std::move(m);
      *result = std::move(c);
    }
    if (result->goal_reached) {
      r.chosen_depth_mm = d;
      break;
    }
    if (d >= top) break;
    // Upwards: first 2 step_mm (the bisection's resolution), then the secant through the last
    // two carved margins aimed at `need`, rounded up to a multiple of step_mm and between one
    // and eight steps up; the last carve at the solid depth (which stands solid, so carved).
    const int left = o.max_carves - k - 1;
    double next = d + 2 * o.step_mm;
    if (prev_d && c.margin_mm > *prev_m) {
      const double slope = (c.margin_mm - *prev_m) / (d - *prev_d);
      const double aim = d + (need - c.margin_mm) / slope;
      next = std::clamp(d + o.step_mm * std::ceil((aim - d) / o.step_mm - 1e-9),
                        d + o.step_mm, d + 8 * o.step_mm);
    }
    prev_d = d;
    prev_m = c.margin_mm;
    d = left <= 1 ? top : std::min(top, next);
  }
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

std::string baseCutSearchJson(const BaseCutSearchResult& r, const BaseCutSearchOptions& o) {
  using J = nlohmann::ordered_json;
  J j;
  j["max_cut_mm"] = o.max_cut_mm;
  j["step_mm"] = o.step_mm;
  auto opt = [](const std::optional<double>& v) { return v ? J(*v) : J(nullptr); };
  j["solid_depth_mm"] = opt(r.solid_depth_mm);
  j["idealized_depth_mm"] = opt(r.idealized_depth_mm);
  j["chosen_depth_mm"] = opt(r.chosen_depth_mm);
  J t = J::array();
  for (const auto& x : r.trials)
    t.push_back({{"depth_mm", x.depth_mm}, {"kind", x.kind}, {"margin_mm", x.margin_mm},
                 {"reaches", x.reaches}});
  j["trials"] = t;
  return j.dump();
}

}  // namespace sfcarve
