// The smallest base cut (base_cut.h) for which a model stands with a required margin.
//
// Three figures of a cut depth d (mm above the lowest point), from cheap to costly:
//   solid:     margin of the uncarved, cut model (clip + cap + divergence theorem);
//   idealized: margin after the first continuous solve on the cut model (prepare + one solve),
//              the best any carving of that lattice can do (not printable);
//   carved:    margin of the full carve (carve.h).
// The search scans the solid margin in steps, bisects the idealized margin below the first
// solid depth that reaches the margin (a quick lower bound on the cut carving needs), then runs
// a few full carves upwards from there. Every depth tried is recorded.
//
// A depth at which nothing is left to carve (Error kNothingToCarve: the cut removes the model,
// the shell fills what is left, no cell fits) ends the scan or counts as a margin of -infinity;
// every other error (bad input, I/O, internal, a cancel of `run`) propagates.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/carve/carve.h"
#include "sfcarve/model/prepare.h"

namespace sfcarve {

struct BaseCutSearchOptions {
  double max_cut_mm = 3.0;   // --max-base-cut: largest depth tried, mm, > 0
  double step_mm = 0.05;     // solid scan step and resolution of the bisection, mm, > 0
  int max_carves = 5;        // full carves at most (auto only), >= 1
  bool IsValid(std::string* error) const;
};

struct BaseCutTrial {
  double depth_mm = 0.0;
  std::string kind;          // "solid" | "idealized" | "carved"
  double margin_mm = 0.0;    // signed distance of the com to the support polygon, mm
  bool reaches = false;      // margin_mm >= min margin
};

struct BaseCutSearchResult {
  std::vector<BaseCutTrial> trials;        // in the order tried
  std::optional<double> solid_depth_mm;    // smallest scanned depth where the solid reaches
  std::optional<double> idealized_depth_mm;  // smallest (bisected) depth where idealized reaches
  std::optional<double> chosen_depth_mm;   // auto: the smallest carved depth that reaches
  double seconds = 0.0;
};

// Margin of the solid model cut at `depth_mm` (0 = uncut), with the carve's contact rule
// (CarveOptions::contactOptions()).
double solidMarginAfterCut(const TriMesh& mesh, double depth_mm, const ContactOptions& contact);

// The idealized margin of prepare(path, prepare_options): the margin after the first
// continuous solve (every cell free, CarveOptions' goal, solver and contact rule), about the
// best any carving of that lattice can do; -infinity when nothing is left to carve.
double idealizedMargin(const std::string& path, const PrepareOptions& prepare_options,
                       const CarveOptions& carve_options, const RunContext& run = RunContext());

// The bounds only (no full carve): the solid scan on `mesh` (the prepared, uncut outer mesh)
// and the idealized bisection (prepare(path) with the cut + one solve per depth). Used for
// the hint when a stand goal is not reached.
// `run`: passed to every stage; a stage line per depth tried ("base cut 0.300 mm: idealized
// margin 0.812 mm").
BaseCutSearchResult boundBaseCut(const std::string& path, const PrepareOptions& prepare_options,
                                 const CarveOptions& carve_options, const TriMesh& mesh,
                                 const BaseCutSearchOptions& options,
                                 const RunContext& run = RunContext());

// --base-cut auto: a carve without cut, the bounds, then full carves upwards from the
// idealized depth: 2 step_mm up first, then along the secant of the last two carved margins
// towards the required margin (1 to 8 steps; at most max_carves, the last at the solid depth,
// or the maximum, when the others do not reach). On return *model and *result
// hold the chosen carve (the smallest depth that reaches; else the best margin tried).
BaseCutSearchResult searchBaseCut(const std::string& path, const PrepareOptions& prepare_options,
                                  const CarveOptions& carve_options,
                                  const BaseCutSearchOptions& options, PrepareResult* model,
                                  CarveResult* result, const RunContext& run = RunContext());

// {"trials": [...], "solid_depth_mm", "idealized_depth_mm", "chosen_depth_mm"} (null if none).
std::string baseCutSearchJson(const BaseCutSearchResult& r, const BaseCutSearchOptions& o);

}  // namespace sfcarve
