// Command-line options shared by the subcommands that read a model (voxelize, carve).
#pragma once
#include <boost/program_options.hpp>
#include <cmath>
#include <cstdio>
#include <string>

#include "cli_common.h"
#include "sfcarve/core/error.h"
#include "sfcarve/model/prepare.h"

namespace sfcarve::cli {
namespace po = boost::program_options;

struct ModelFlags {
  PrepareOptions prepare;
  int threads = 0;
  std::string base_cut;     // --base-cut MM | auto ("" = none)
  bool base_cut_auto = false;
  bool verbose = false;     // --verbose: progress lines, and the solver library's log lines
};

inline po::options_description modelOptions(ModelFlags& f) {
  po::options_description d("model and lattice");
  d.add_options()
      ("grid", po::value(&f.prepare.grid_name), "level-set grid to use from a .vdb input (default: the first level-set float grid)")
      ("up", po::value(&f.prepare.read.up)->default_value("z"), "input axis that points up: x|y|z|-x|-y|-z")
      ("scale", numberValue(&f.prepare.read.scale, 1.0), "uniform scale applied after unit conversion")
      ("units", po::value(&f.prepare.read.units)->default_value("mm"), "units of the input: mm|cm|m|in")
      ("voxel", po::value(&f.prepare.shell.voxel_mm)->default_value(0.0, "auto"), "level-set voxel size, mm (auto: cell/5, bounded by the model size)")
      ("shell", numberValue(&f.prepare.shell.shell_mm, 0.5), "solid outer wall kept uncarved, mm")
      ("cell", po::value(&f.prepare.lattice.cell_mm)->default_value(0.0, "auto"), "lattice cell edge length, mm (auto: ~30k cells in the body)")
      ("alpha", numberValue(&f.prepare.lattice.alpha_deg, 30.0), "wall angle from vertical, degrees, in (0, 60]")
      ("base-cut", po::value(&f.base_cut), "cut the model flat at (lowest z + MM) first and cap the cut: the cap is the contact region (carve also takes `auto`)")
      ("max-cells", po::value(&f.prepare.limits.max_cells)->default_value(4e6, "4e6"), "refuse (exit 2, before any work) a lattice estimated above this many cells")
      ("max-voxels", po::value(&f.prepare.limits.max_voxels)->default_value(3e8, "3e8"), "refuse (exit 2, before any work) a level set estimated above this many voxels")
      ("threads", po::value(&f.threads)->default_value(0), "worker threads (0 = all cores)")
      ("verbose", po::bool_switch(&f.verbose), "progress lines on stderr (as SFCARVE_PROGRESS=1), and the log lines of the solver library (Ceres, through glog), silenced otherwise");
  return d;
}

// Validates before any work; "negative cell" is caught here since 0 means auto.
inline void checkModelFlags(ModelFlags& f, const po::variables_map& vm) {
  if (f.base_cut == "auto") {
    f.base_cut_auto = true;
  } else if (!f.base_cut.empty()) {
    size_t used = 0;
    double d = -1;
    try {
      d = std::stod(f.base_cut, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != f.base_cut.size() || !(d >= 0) || !std::isfinite(d))
      throw sfcarve::Error(sfcarve::ErrorCode::kBadOptions,
                           "--base-cut must be a depth in mm >= 0 or auto (got '" + f.base_cut + "')");
    f.prepare.base_cut.depth_mm = d;
  }
  if (vm.count("cell") && !vm["cell"].defaulted() && !(f.prepare.lattice.cell_mm > 0))
    throw sfcarve::Error(sfcarve::ErrorCode::kBadOptions, "--cell must be a positive length in mm");
  if (vm.count("voxel") && !vm["voxel"].defaulted() && !(f.prepare.shell.voxel_mm > 0))
    throw sfcarve::Error(sfcarve::ErrorCode::kBadOptions, "--voxel must be a positive length in mm");
  if (f.threads < 0) throw sfcarve::Error(sfcarve::ErrorCode::kBadOptions, "--threads must be >= 0");
  std::string err;
  if (!f.prepare.IsValid(&err)) throw sfcarve::Error(sfcarve::ErrorCode::kBadOptions, err);
}

// Parses argv with a positional IN; throws Error(kBadOptions) on unknown/malformed options.
inline po::variables_map parseArgs(int argc, char** argv, const po::options_description& all,
                                   const char* positional = "input") {
  po::positional_options_description pos;
  pos.add(positional, 1);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(all).positional(pos).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    throw sfcarve::Error(sfcarve::ErrorCode::kBadOptions, std::string(e.what()) + " (see --help)");
  }
  return vm;
}

}  // namespace sfcarve::cli
