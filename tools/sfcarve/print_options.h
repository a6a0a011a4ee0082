// Command-line options of `sfcarve carve` that describe how the model will be printed
// (print_model.h): --slicer --infill --perimeters --extrusion-width --solid-layers
// --layer-height --slicer-config --slicer-setting.
#pragma once
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdio>
#include <limits>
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
  double extrusion_width = 0.0, layer_height = 0.0, first_layer_height = 0.0;
  std::string slicer_config;
  std::string slicer = "prusaslicer";
  std::vector<std::string> slicer_settings;  // KEY=VALUE in the slicer's own names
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
      ("first-layer-height", numberValue(&f.first_layer_height, ps.first_layer_height_mm), "first layer height, mm: the ground contact is the section at half of it above the lowest point, the section the slicer prints as the first layer (default: the slicer's, PrusaSlicer 0.35, Cura 0.2)")
      ("slicer", po::value(&f.slicer)->default_value(f.slicer), "whose rules the print model follows: prusaslicer (PrusaSlicer 2.5) or cura (CuraEngine 4.13; defaults 2 walls of 0.4 mm, 4/4 skin layers, 0.2 mm layers, grid infill)")
      ("slicer-config", po::value(&f.slicer_config), "the slicer's settings: PrusaSlicer .ini (fill_density, perimeters, perimeter_extrusion_width / extrusion_width, top/bottom_solid_layers, layer_height) or, with --slicer cura, a Cura profile's resolved values (layer_height, wall_line_count, line_width, top_layers, bottom_layers, infill_sparse_density, infill_line_distance, infill_pattern); explicit options override")
      ("slicer-setting", po::value(&f.slicer_settings)->composing(), "KEY=VALUE in the slicer's own setting names (as in --slicer-config; repeatable), e.g. --slicer cura --slicer-setting infill_line_distance=4");
  return d;
}

inline bool given(const po::variables_map& vm, const char* name) {
  return vm.count(name) && !vm[name].defaulted();
}

// Defaults <- --slicer-config <- explicit options. Throws Error(kBadOptions / kBadInput).
inline PrintSettings resolvePrintSettings(const PrintFlags& f, const po::variables_map& vm) {
  if (f.slicer != "prusaslicer" && f.slicer != "cura")
    throw Error(ErrorCode::kBadOptions,
                "--slicer must be prusaslicer or cura (got '" + f.slicer + "')");
  const bool cura = f.slicer == "cura";
  PrintSettings ps = cura ? curaDefaults() : f.defaults;
  // The slicer's default pattern unless a setting names one: PrusaSlicer's stars, Cura's grid
  // (rectilinear and lines when solid, below).
  ps.fill_pattern = cura ? "grid" : "stars";
  ps.infill_fraction = std::numeric_limits<double>::quiet_NaN();  // unless a setting gives it
  if (!f.slicer_config.empty()) readSlicerConfig(f.slicer_config, &ps);
  if (!f.slicer_settings.empty()) {
    std::vector<std::pair<std::string, std::string>> values;
    for (const auto& kv : f.slicer_settings) {
      const size_t eq = kv.find('=');
      if (eq == std::string::npos || eq == 0)
        throw Error(ErrorCode::kBadOptions, "--slicer-setting needs KEY=VALUE (got '" + kv + "')");
      values.emplace_back(kv.substr(0, eq), kv.substr(eq + 1));
    }
    applySlicerSettings(values, "--slicer-setting", &ps);
  }
  if (given(vm, "infill") || std::isnan(ps.infill_fraction)) ps.infill_fraction = f.infill;
  if (cura && ps.infill_fraction >= 1.0 && ps.fill_pattern == "grid") ps.fill_pattern = "lines";
  if (given(vm, "perimeters")) ps.perimeters = f.perimeters;
  if (given(vm, "extrusion-width")) ps.extrusion_width_mm = f.extrusion_width;
  if (given(vm, "solid-layers")) ps.top_solid_layers = ps.bottom_solid_layers = f.solid_layers;
  if (given(vm, "layer-height")) ps.layer_height_mm = f.layer_height;
  if (given(vm, "first-layer-height")) ps.first_layer_height_mm = f.first_layer_height;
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
