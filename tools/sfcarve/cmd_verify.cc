// sfcarve verify MESH: independent printability and mass-property check of any closed mesh.
#include <boost/program_options.hpp>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <iostream>
#include <sstream>
#include <string>

#include "cli_common.h"
#include "cli_run.h"
#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/check/gcode.h"
#include "sfcarve/check/gcode_compare.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/check/verify.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve::cli {

namespace {
// The --json report, written to a temporary name and renamed (atomic_file.h).
void writeJsonFile(const std::string& path, const nlohmann::json& j, const RunContext& run) {
  const std::string text = j.dump(2) + "\n";
  writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.close();
    if (!f) throw Error(ErrorCode::kIo, "cannot write " + tmp);
  }, run);
}

// Refuses (exit 2) each of `flags` given on the command line: "--FLAG WHY".
void refuseGiven(const boost::program_options::variables_map& vm,
                 std::initializer_list<const char*> flags, const std::string& why) {
  for (const char* f : flags)
    if (vm.count(f) && !vm[f].defaulted())
      throw Error(ErrorCode::kBadOptions, std::string("--") + f + " " + why);
}
}  // namespace
namespace po = boost::program_options;

// verify --gcode: the analysis is gcode.h / gcode_compare.h; this prints and writes JSON.
static int runVerifyGcode(const std::string& path, const GcodeOptions& options,
                          const std::string& report_path, const std::string& json_path,
                          bool quiet, const RunContext& run) {
  std::string err;
  if (!options.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  if (!json_path.empty()) checkWritable(json_path, run);
  Stopwatch sw;
  const GcodeResult r = analyzeGcodeFile(path, options, run);
  nlohmann::json j = r.toJson();
  j["input"] = path;
  std::string compared;
  if (!report_path.empty()) {
    const GcodeComparison c = compareWithCarve(r, readCarveReport(report_path));
    j["carve_report"] = report_path;
    j["comparison"] = c.toJson();
    compared = c.summary();
  }
  if (!json_path.empty()) {
    writeJsonFile(json_path, j, run);
  }
  if (quiet) {
    std::printf("%s %s\n", r.passed() ? "PASS" : "FAIL", path.c_str());
  } else {
    std::printf("sfcarve verify --gcode %s\n", path.c_str());
    std::fputs(r.summary().c_str(), stdout);
    if (!compared.empty()) std::printf("against %s:\n%s", report_path.c_str(), compared.c_str());
    std::printf("time: %.2f s\n", sw.seconds());
  }
  return r.passed() ? 0 : 1;
}

int runVerify(int argc, char** argv, RunContext& run) {
  VerifyOptions opt;
  MeshReadOptions read;
  std::string mesh_path, json_path, gcode_path, report_path, axis, spin_point, slicer;
  double min_margin = 0.0, spin_tol_deg = 0.0, filament_diameter = 0.0, line_width = 0.0,
         first_layer_mm = 0.0;
  int threads = 0;
  bool quiet = false;

  po::options_description d(
      std::string(
          "usage: sfcarve verify MESH [options]\n"
          "       sfcarve verify --gcode FILE.gcode [--stand] [--spin] [--report NAME.json]\n"
          "\n"
          "Checks any closed multi-shell triangle mesh (STL, OBJ, PLY, OFF, 3MF), using only the\n"
          "mesh: topology (closed, oriented, shells, voids = inward-facing shells), mass\n"
          "properties (volume, centre of mass, inertia), and printability slice by slice: islands\n"
          "and overhang over internal voids fail; overhang of the outer surface is reported only.\n\n") +
      kExitCodesHelp + "\noptions");
  // clang-format off
  d.add_options()
      ("help,h", "show this help")
      ("json", po::value(&json_path), "write the machine-readable report to FILE")
      ("layer", po::value(&opt.layer_mm)->default_value(opt.layer_mm, "0.2"),
       "layer height, mm")
      ("max-overhang", numberValue(&opt.max_overhang_deg, opt.max_overhang_deg),
       "largest overhang over voids, degrees from vertical: material may reach "
       "layer*tan(angle) + one pixel beyond the layer below")
      ("pixel", po::value(&opt.pixel_mm)->default_value(opt.pixel_mm, "0.05"),
       "raster pixel size in xy, mm")
      ("stand", po::bool_switch(&opt.stand),
       "check that the centre of mass projects inside the support polygon")
      ("contact-eps", po::value(&opt.contact_eps_mm)->default_value(opt.contact_eps_mm, "0.175"),
       "height of the contact section above the lowest point, mm (half the first layer height, "
       "as a slicer prints it; default: PrusaSlicer's)")
      ("slicer", po::value(&slicer),
       "the slicer that will print the mesh, prusaslicer or cura: the contact section is at "
       "half its first layer height (PrusaSlicer 0.35 mm, Cura 0.2 mm), as sfcarve carve "
       "--slicer takes it")
      ("first-layer-height", numberValue(&first_layer_mm, 0.0),
       "first layer height, mm: the contact section is at half of it (overrides the "
       "--slicer's)")
      ("spin", po::bool_switch(&opt.spin),
       "report spin properties (E_spin, axis angle, com offset); informational")
      ("max-spin-energy", numberValue(&opt.max_spin_energy, 0.0),
       "with --spin: fail when E_spin exceeds this (0 = off)")
      ("max-axis-angle", numberValue(&opt.max_axis_angle_deg, 0.0),
       "with --spin: fail when the largest principal axis is farther from the spin axis, "
       "degrees (0 = off)")
      ("spin-tol-deg", po::value(&spin_tol_deg),
       "with --spin: same as --max-axis-angle (the name sfcarve carve uses)")
      ("spin-tol-mm", numberValue(&opt.max_com_offset_mm, 0.0),
       "with --spin: fail when the centre of mass is farther from the spin axis, mm (0 = off)")
      ("axis", po::value(&axis)->default_value("z"),
       "with --spin: the spin axis, z (a top) or x | y (a yo-yo, carve --goal yoyo)")
      ("spin-point", po::value(&spin_point),
       "with --spin: a point X,Y,Z (mm) of the spin axis (default z: the lowest point of a "
       "pointed bottom, else the centre of the contact region; x, y: the bounding-box centre)")
      ("worst", po::value(&opt.worst_layers)->default_value(opt.worst_layers),
       "how many worst layers to list per defect kind")
      ("up", po::value(&read.up)->default_value(read.up),
       "input axis that points up: x|y|z|-x|-y|-z")
      ("units", po::value(&read.units)->default_value(read.units),
       "units of the input: mm|cm|m|in")
      ("scale", numberValue(&read.scale, read.scale),
       "uniform scale applied after unit conversion")
      ("threads", po::value(&threads)->default_value(0), "worker threads (0 = all cores)")
      ("quiet,q", po::bool_switch(&quiet), "print only the verdict line")
      ("gcode", po::value(&gcode_path),
       "check a sliced G-code file instead of a mesh: mass properties of the object's "
       "extrusions (PrusaSlicer's and Cura's ;TYPE: labels, Slic3r's --gcode-comments; purge "
       "lines, skirt, brim, wipe and custom G-code left out), first-layer footprint, --stand "
       "and --spin as for a mesh")
      ("filament-diameter", numberValue(&filament_diameter, 0.0),
       "with --gcode: filament diameter, mm (0 = the file's filament_diameter comment, else "
       "1.75; Cura writes none)")
      ("line-width", numberValue(&line_width, 0.0),
       "with --gcode: extrusion width for the footprint where the file has no ;WIDTH: "
       "comment, mm (0 = the slicer's default: Cura 0.4, else 0.45)")
      ("report", po::value(&report_path),
       "with --gcode: a carve's JSON report; prints predicted vs printed centre of mass, the "
       "G-code placed by matching the footprint centroid to the carve's contact region")
      ("min-margin", numberValue(&min_margin, 0.0),
       "with --stand (mesh or --gcode): fail unless the support margin reaches this, mm")
      ("float", po::bool_switch(&opt.floating),
       "check that it floats upright: heel-free, metacentric height, righting arm up to 45 "
       "degrees of heel (the outer shells displace the fluid; voids are sealed air)")
      ("density", numberValue(&opt.float_options.density_g_cm3, opt.float_options.density_g_cm3),
       "with --float: the material's density, g/cm^3 (PLA 1.24)")
      ("fluid-density",
       numberValue(&opt.float_options.fluid_density_g_cm3, opt.float_options.fluid_density_g_cm3),
       "with --float: the fluid's density, g/cm^3 (fresh water 1)")
      ("reserve", numberValue(&opt.float_reserve, opt.float_reserve),
       "with --float: the least fraction of the envelope's volume above the water")
      ("float-tol-mm", numberValue(&opt.float_tol_mm, opt.float_tol_mm),
       "with --float: the centre of mass at most this far beside the centre of buoyancy, mm")
      ("min-gm", po::value(&opt.min_gm_mm)->default_value(-1.0, "2 % of the height"),
       "with --float: the least metacentric height, mm");
  po::options_description hidden;
  hidden.add_options()("mesh", po::value(&mesh_path), "input mesh");
  // clang-format on
  po::options_description all;
  all.add(d).add(hidden);
  po::positional_options_description pos;
  pos.add("mesh", 1);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(argc, argv).options(all).positional(pos).run(), vm);
    po::notify(vm);
  } catch (const po::error& e) {
    throw Error(ErrorCode::kBadOptions, std::string(e.what()) + " (see sfcarve verify --help)");
  }
  if (vm.count("help")) {
    std::cout << d << "\n";
    return kExitOk;
  }
  if (vm.count("spin-tol-deg")) {
    if (!vm["max-axis-angle"].defaulted() && opt.max_axis_angle_deg != spin_tol_deg)
      throw Error(ErrorCode::kBadOptions, "--spin-tol-deg and --max-axis-angle disagree");
    opt.max_axis_angle_deg = spin_tol_deg;
  }
  // Every option is honoured or refused: the figures an option sets need the check it is for.
  if (!opt.spin)
    refuseGiven(vm, {"axis", "spin-point", "max-spin-energy", "max-axis-angle", "spin-tol-deg",
                     "spin-tol-mm"},
                "needs --spin");
  if (!opt.stand) refuseGiven(vm, {"min-margin"}, "needs --stand");
  if (!opt.floating)
    refuseGiven(vm, {"density", "fluid-density", "reserve", "float-tol-mm", "min-gm"},
                "needs --float");
  if (!opt.stand && !opt.spin)
    refuseGiven(vm, {"contact-eps", "slicer", "first-layer-height"}, "needs --stand or --spin");
  if (axis == "x" || axis == "y" || axis == "z") opt.spin_axis = axis[0] - 'x';
  else throw Error(ErrorCode::kBadOptions, "--axis must be x, y or z (got '" + axis + "')");
  if (!spin_point.empty()) {
    std::istringstream in(spin_point);
    Eigen::Vector3d p;
    char c1 = 0, c2 = 0;
    if (!(in >> p.x() >> c1 >> p.y() >> c2 >> p.z()) || c1 != ',' || c2 != ',' ||
        !(in >> std::ws).eof())
      throw Error(ErrorCode::kBadOptions, "--spin-point must be X,Y,Z in mm (got '" + spin_point + "')");
    opt.spin_point = p;
  }
  if (threads < 0) throw Error(ErrorCode::kBadOptions, "--threads must be >= 0");
  if (!gcode_path.empty()) {
    if (!mesh_path.empty())
      throw Error(ErrorCode::kBadOptions, "give either MESH or --gcode FILE, not both");
    // What only a mesh has: the slice-by-slice print check, an input frame to convert and a
    // contact band (a print's support is its first layer, gcode.h).
    refuseGiven(vm, {"layer", "max-overhang", "pixel", "worst"},
                "is for a mesh: --gcode has no slice-by-slice print check");
    refuseGiven(vm, {"up", "units", "scale"},
                "is for a mesh: --gcode reads the G-code's own frame, in mm");
    refuseGiven(vm, {"contact-eps", "slicer", "first-layer-height"},
                "is for a mesh: with --gcode the support is the first layer's footprint");
    refuseGiven(vm, {"float"},
                "is for a mesh: a G-code file does not hold the closed outer surface that "
                "displaces the fluid");
    GcodeOptions g;
    g.stand = opt.stand;
    g.spin = opt.spin;
    g.min_margin_mm = min_margin;
    g.max_spin_energy = opt.max_spin_energy;
    g.max_axis_angle_deg = opt.max_axis_angle_deg;
    g.max_com_offset_mm = opt.max_com_offset_mm;
    g.spin_axis = opt.spin_axis;
    g.spin_point = opt.spin_point;
    g.filament_diameter_mm = filament_diameter;
    g.default_width_mm = line_width;
    const auto gc = setThreads(threads);
    return runVerifyGcode(gcode_path, g, report_path, json_path, quiet, run);
  }
  if (!report_path.empty()) throw Error(ErrorCode::kBadOptions, "--report needs --gcode");
  // The contact section from the slicer's first layer (print_settings.h), as carve takes it.
  const bool by_slicer = vm.count("slicer") > 0, by_layer = !vm["first-layer-height"].defaulted();
  if (by_slicer || by_layer) {
    if (!vm["contact-eps"].defaulted())
      throw Error(ErrorCode::kBadOptions,
                  "give --contact-eps or --slicer / --first-layer-height, not both");
    // The slicer's settings, validated as carve's are (PrintSettings::IsValid: the slicer's
    // name, the first layer's range).
    PrintSettings ps = slicer == "cura" ? curaDefaults() : prusaSlicerDefaults();
    if (by_slicer) ps.slicer = slicer;
    if (by_layer) ps.first_layer_height_mm = first_layer_mm;
    std::string why;
    if (!ps.IsValid(&why))
      throw Error(ErrorCode::kBadOptions, "--slicer / --first-layer-height: " + why);
    opt.contact_eps_mm = ps.contactHeightMm();
  }
  refuseGiven(vm, {"filament-diameter", "line-width"}, "is for --gcode (a mesh has no filament)");
  opt.min_margin_mm = min_margin;
  if (mesh_path.empty())
    throw Error(ErrorCode::kBadOptions, "missing MESH (see sfcarve verify --help)");
  std::string err;
  if (!opt.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  if (!read.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  if (!json_path.empty()) checkWritable(json_path, run);
  const auto gc = setThreads(threads);

  Stopwatch sw;
  const MeshReadResult in = readMesh(mesh_path, read, run);
  const double t_read = sw.seconds();
  const VerifyReport rep = verifyMesh(in.mesh, opt, run);
  const double t_all = sw.seconds();

  if (!json_path.empty()) {
    nlohmann::json j = rep.toJson();
    j["input"] = mesh_path;
    j["warnings"] = in.warnings;
    writeJsonFile(json_path, j, run);
  }
  if (quiet) {
    std::printf("%s %s\n", rep.passed() ? "PASS" : "FAIL", mesh_path.c_str());
  } else {
    std::printf("sfcarve verify %s\n", mesh_path.c_str());
    for (const auto& w : in.warnings) std::printf("warning: %s\n", w.c_str());
    std::fputs(rep.summary().c_str(), stdout);
    std::printf("time: read %.2f s, verify %.2f s\n", t_read, t_all - t_read);
  }
  return rep.passed() ? kExitOk : kExitCheckFailed;
}

}  // namespace sfcarve::cli
