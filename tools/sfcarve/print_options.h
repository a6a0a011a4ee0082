// Command-line options of `sfcarve carve` that describe how the model will be printed
// (print_model.h): --infill --perimeters --extrusion-width --solid-layers --layer-height
// --slicer-config.
#pragma once
#include <boost/program_options.hpp>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "cli_common.h"
#include "sfcarve/core/error.h"
#include "sfcarve/model/prepare.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve::cli {
namespace po = boost::program_options;

struct PrintFlags {
  PrintSettings defaults = prusaSlicerDefaults();
  double infill = 1.0;
  int perimeters = 0, solid_layers = 0;
  double extrusion_width = 0.0, layer_height = 0.0;
  std::string slicer_config;
};

inline po::options_description printOptions(PrintFlags& f) {
  po::options_description d(
      "print (the mass model; defaults are PrusaSlicer 2.5's built-in settings)");
  const PrintSettings& ps = f.defaults;
  d.add_options()
      ("infill", numberValue(&f.infill, 1.0), "sparse infill density, (0, 1]; 1 = solid (the paper's model). < 1: optimise the print as sliced (perimeters around every void, skins, infill)")
      ("perimeters", po::value(&f.perimeters)->default_value(ps.perimeters), "perimeter loops around every contour")
      ("extrusion-width", numberValue(&f.extrusion_width, ps.extrusion_width_mm), "perimeter extrusion width, mm (PrusaSlicer: 1.125 x the 0.4 mm nozzle)")
      ("solid-layers", po::value(&f.solid_layers)->default_value(ps.top_solid_layers), "top and bottom solid layers")
      ("layer-height", numberValue(&f.layer_height, ps.layer_height_mm), "layer height, mm")
      ("slicer-config", po::value(&f.slicer_config), "PrusaSlicer .ini: fill_density, perimeters, perimeter_extrusion_width / extrusion_width, top/bottom_solid_layers, layer_height (explicit options override)");
  return d;
}

inline bool given(const po::variables_map& vm, const char* name) {
  return vm.count(name) && !vm[name].defaulted();
}

// Defaults <- --slicer-config <- explicit options. Throws Error(kBadOptions / kBadInput).
inline PrintSettings resolvePrintSettings(const PrintFlags& f, const po::variables_map& vm) {
  PrintSettings ps = f.defaults;
  ps.fill_pattern = "stars";  // PrusaSlicer's default (replaced below when the fill is solid)
  if (!f.slicer_config.empty()) readSlicerConfig(f.slicer_config, &ps);
  if (given(vm, "infill") || f.slicer_config.empty()) ps.infill_fraction = f.infill;
  if (given(vm, "perimeters")) ps.perimeters = f.perimeters;
  if (given(vm, "extrusion-width")) ps.extrusion_width_mm = f.extrusion_width;
  if (given(vm, "solid-layers")) ps.top_solid_layers = ps.bottom_solid_layers = f.solid_layers;
  if (given(vm, "layer-height")) ps.layer_height_mm = f.layer_height;
  if (!(ps.infill_fraction > 0.0 && ps.infill_fraction <= 1.0))
    throw Error(ErrorCode::kBadOptions, "--infill must be in (0, 1]");
  // PrusaSlicer's default pattern (stars) cannot fill solid; rectilinear can.
  if (ps.infill_fraction >= 1.0 && ps.fill_pattern == "stars") ps.fill_pattern = "rectilinear";
  std::string err;
  if (!ps.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  return ps;
}

// With sparse infill: raises the shell to minShellForPrintMm (so no void's solid layer
// overlaps the outer perimeters and skins) and, when --cell is not given, sets the smallest
// automatic cell (minCellForPrintMm) so that carving can remove mass. Each change is a note
// on stderr and in *notes.
inline void adaptToPrint(const PrintSettings& ps, double t_min_mm, double alpha_deg,
                         const po::variables_map& vm, PrepareOptions* prep,
                         std::vector<std::string>* notes) {
  if (!(ps.infill_fraction < 1.0)) return;
  auto note = [&](const std::string& m) {
    std::fprintf(stderr, "sfcarve: note: %s\n", m.c_str());
    notes->push_back(m);
  };
  const double shell = minShellForPrintMm(ps);
  if (prep->shell.shell_mm < shell) {
    std::ostringstream m;
    m << "shell raised from " << prep->shell.shell_mm << " to " << shell
      << " mm (perimeters x width / solid layers x layer height): the solid layer around a void "
         "must not overlap the outer perimeters and skins";
    prep->shell.shell_mm = shell;
    note(m.str());
  }
  if (!given(vm, "cell")) {
    const double cell = minCellForPrintMm(ps, t_min_mm, alpha_deg);
    prep->min_auto_cell_mm = cell;
    std::ostringstream m;
    m << "automatic cell at least " << cell
      << " mm: with sparse infill every void gets perimeters; a void at the thinnest walls (tmin) "
         "must be at least as wide as the perimeters on both sides (2 x "
      << perimeterThicknessMm(ps) << " mm), smaller voids only add mass";
    note(m.str());
  }
}

}  // namespace sfcarve::cli
