// sfcarve carve IN --goal stand -o OUTDIR : the whole pipeline, writing mesh + .vdb + JSON.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli_common.h"
#include "cli_run.h"
#include "model_options.h"
#include "print_options.h"
#include "sfcarve/core/atomic_file.h"
#include "sfcarve/carve/base_cut_search.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/format_text.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/carve/report.h"

namespace sfcarve::cli {

static Eigen::Vector2d parseXY(const std::string& s) {
  std::istringstream in(s);
  double x, y;
  char comma;
  if (!(in >> x >> comma >> y) || comma != ',' || !(in >> std::ws).eof())
    throw Error(ErrorCode::kBadOptions, "--target must be X,Y in mm (got '" + s + "')");
  return {x, y};
}

static Eigen::Vector3d parseXYZ(const std::string& s) {
  std::istringstream in(s);
  double x, y, z;
  char c1, c2;
  if (!(in >> x >> c1 >> y >> c2 >> z) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof())
    throw Error(ErrorCode::kBadOptions, "--spin-point must be X,Y,Z in mm (got '" + s + "')");
  return {x, y, z};
}

// The table-3 lines of a spin / yoyo carve.
static void printSpinFigures(const CarveResult& r, const Eigen::Vector3d& origin) {
  const SpinFigures& m = r.measured_spin;
  const Eigen::Vector3d sp = toInputFrame(r.spin_point, origin);
  std::printf("spin axis      %s through (%.3f, %.3f, %.3f) mm\n", spinAxisName(m.axis), sp.x(),
              sp.y(), sp.z());
  auto row = [](const char* name, const SpinFigures& f) {
    std::printf("  %-12s E_spin %.4f | com %.4f mm from the axis | largest axis %.3f deg | "
                "moments %.5g %.5g %.5g mm^5\n",
                name, f.e_spin, f.com_offset_mm, f.axis_angle_deg, f.principal_moments[0],
                f.principal_moments[1], f.principal_moments[2]);
  };
  row("input", r.input.spin);
  row("idealized", r.idealized.spin);
  row("naive", r.naive.spin);
  row("dithered", r.dithered.spin);
  row("mesh", m);
}

int runCarve(int argc, char** argv, RunContext& run) {
  ModelFlags f;
  CarveOptions co;
  std::string in, outdir, goal = "stand", format = "stl", target, spin_point, axis;
  bool no_refine = false;
  PrintFlags pf;
  BaseCutSearchOptions bs;
  po::options_description main(
      std::string("usage: sfcarve carve IN --goal stand -o OUTDIR [options]\n\n"
                  "Carves support-free voids so the printed model stands (or spins). Writes\n"
                  "OUTDIR/NAME.stl (outer surface + inward void shells), OUTDIR/NAME.vdb (grids\n"
                  "shell, cells, voids) and OUTDIR/NAME.json (report).\n\n") +
      kExitCodesHelp + "\noptions");
  main.add_options()("help,h", "show this help")
      ("input", po::value(&in), "input model (.obj .stl .ply .off .3mf, or .vdb level set)")
      ("output,o", po::value(&outdir), "output directory (created if missing)")
      ("goal", po::value(&goal)->default_value("stand"), "stand | spin (a top, about z) | yoyo (about --axis x|y)")
      ("format", po::value(&format)->default_value("stl"), "mesh format: stl | obj | 3mf")
      ("target", po::value(&target), "stand target X,Y in mm (default: centre of the contact region)")
      ("axis", po::value(&axis), "yoyo: the horizontal spin axis, x | y (spin: z)")
      ("spin-point", po::value(&spin_point), "spin/yoyo: a point X,Y,Z (mm, world) of the spin axis (default spin: the lowest point of a pointed bottom, else the centre of the contact region; yoyo: the centre of the bounding box)")
      ("w-spin", numberValue(&co.w_spin, co.w_spin), "spin/yoyo: weight of E_spin = (I11^2 + I22^2 + 2 I12^2) / I33^2 (axis 3 = spin axis)")
      ("w-com", numberValue(&co.w_com, co.w_com), "spin/yoyo: weight of E_com, the squared distance (mm^2) of the centre of mass from the spin axis, per mm^2")
      ("w-axis", numberValue(&co.w_axis, co.w_axis), "spin/yoyo: weight of E_axis = (I13^2 + I23^2) / I33^2 (the spin axis is a principal axis)")
      ("spin-tol-deg", numberValue(&co.spin_tol.axis_deg, co.spin_tol.axis_deg), "spin/yoyo goal: the largest-moment principal axis at most this far from the spin axis, degrees")
      ("spin-tol-mm", numberValue(&co.spin_tol.com_mm, co.spin_tol.com_mm), "spin/yoyo goal: the centre of mass at most this far from the spin axis, mm")
      ("contact-eps", numberValue(&co.contact_eps_mm, 0.1), "height above the lowest point that counts as ground contact, mm")
      ("min-margin", numberValue(&co.min_margin_mm, 1.0), "stand goal: the centre of mass must be at least this far inside the support polygon, mm")
      ("max-base-cut", numberValue(&bs.max_cut_mm, 3.0), "largest cut tried by --base-cut auto and by the hint when the goal is not reached, mm")
      ("tmin", numberValue(&co.t_min_mm, 0.25), "minimum printable wall (perpendicular), mm")
      ("max-iter", po::value(&co.max_iterations)->default_value(5), "maximum solve+dither iterations")
      ("no-refine", po::bool_switch(&no_refine), "skip the post-dither refinement (local search on the exact energy)")
      ("samples-per-cell", po::value(&co.voids.samples_per_cell)->default_value(0, "auto"), "void SDF samples per cell edge (auto: 4 or 8 when that puts at least 1.5 samples across the thinnest wall, 2 tmin, else 16)")
      ("adaptivity", numberValue(&co.voids.adaptivity, 0.0), "volumeToMesh adaptivity of the voids, [0, 1]");
  po::options_description all;
  all.add(main).add(modelOptions(f)).add(printOptions(pf));
  auto vm = parseArgs(argc, argv, all);
  if (vm.count("help")) {
    std::cout << all << "\n";
    return kExitOk;
  }
  if (in.empty()) throw Error(ErrorCode::kBadOptions, "no input file given (see --help)");
  if (outdir.empty()) throw Error(ErrorCode::kBadOptions, "no output directory given: use -o OUTDIR");
  if (goal == "stand") co.goal = Goal::kStand;
  else if (goal == "spin") co.goal = Goal::kSpin;
  else if (goal == "yoyo") co.goal = Goal::kYoyo;
  else throw Error(ErrorCode::kBadOptions, "--goal must be stand, spin or yoyo (got '" + goal + "')");
  if (!axis.empty()) co.spin_axis = parseSpinAxis(axis);
  if (co.goal == Goal::kYoyo && axis.empty())
    throw Error(ErrorCode::kBadOptions, "--goal yoyo needs --axis x or y");
  if (!spin_point.empty()) co.spin_point = parseXYZ(spin_point);
  if (!target.empty()) co.target = parseXY(target);
  co.refine = !no_refine;
  parseMeshFormat(format);
  checkModelFlags(f, vm);
  co.print = resolvePrintSettings(pf, vm);
  adaptToPrint(co.print, co.t_min_mm, f.prepare.lattice.alpha_deg, vm, &f.prepare, &co.print_notes);
  std::string err;
  if (!bs.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  if (f.base_cut_auto && co.goal != Goal::kStand)
    throw Error(ErrorCode::kBadOptions, "--base-cut auto is for --goal stand");
  co.num_threads = f.threads > 0 ? f.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  if (!co.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  f.prepare.shell.keep_surface = co.print.infill_fraction < 1.0;  // only the print model reads it
  {
    std::error_code ec;
    std::filesystem::create_directories(outdir, ec);
    checkWritable((std::filesystem::path(outdir) / "probe").string(), run);
  }
  auto tc = setThreads(f.threads);
  setUpOutput(run, f.verbose);
  Stopwatch total;
  PrepareResult model;
  CarveResult r;
  std::optional<BaseCutSearchResult> search, hint;
  if (f.base_cut_auto) {
    search = searchBaseCut(in, f.prepare, co, bs, &model, &r, run);
    for (const auto& w : model.warnings) std::fprintf(stderr, "sfcarve: warning: %s\n", w.c_str());
  } else {
    model = prepare(in, f.prepare, run);
    for (const auto& w : model.warnings) std::fprintf(stderr, "sfcarve: warning: %s\n", w.c_str());
    run.progress(std::to_string(model.lattice.grid->size()) + " cells");
    r = carve(model, co, run);
  }
  if (co.goal == Goal::kStand && !r.goal_reached && !f.base_cut_auto) {
    // What would help: the smallest base cut under the maximum, from the bounds only. Cuts
    // are measured from the lowest point of the input, so an explicit cut is added to.
    run.progress("goal not reached: bounding the base cut that would help");
    PrepareOptions p0 = f.prepare;
    const double done = p0.base_cut.depth_mm;
    p0.base_cut.depth_mm = 0;
    const TriMesh* uncut = &model.outer;
    PrepareResult m0;
    if (done > 0) {
      m0 = prepare(in, p0, run);
      uncut = &m0.outer;
    }
    hint = boundBaseCut(in, p0, co, *uncut, bs, run);
  }
  {
    // A far model (prepare.h) keeps its input-frame coordinates: say when the mesh format
    // cannot hold them to 1% of a voxel (binary STL is float32).
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    r.mesh.bounds(&lo, &hi);
    const double far = std::max(toInputFrame(lo, model.origin_mm).cwiseAbs().maxCoeff(),
                                toInputFrame(hi, model.origin_mm).cwiseAbs().maxCoeff());
    const double err = meshCoordinateRoundingMm(parseMeshFormat(format), far);
    if (err > 0.01 * model.shell.voxel_mm) {
      char b[320];
      std::snprintf(b, sizeof b,
                    "the model lies %.3g mm from the origin: the %s output rounds its "
                    "coordinates by up to %.3g mm (voxel %.3g mm); use --format obj or 3mf, "
                    "which keep them, or move the model near the origin",
                    far, format.c_str(), err, model.shell.voxel_mm);
      std::fprintf(stderr, "sfcarve: warning: %s\n", b);
      model.warnings.push_back(b);
    }
  }
  std::string report = carveReportJson(model, co, r, in);
  if (search || hint) {
    auto j = nlohmann::ordered_json::parse(report);
    j[search ? "base_cut_search" : "base_cut_hint"] =
        nlohmann::ordered_json::parse(baseCutSearchJson(search ? *search : *hint, bs));
    report = j.dump(2) + "\n";
  }
  CarveOutputs out = writeCarveOutputs(outdir, model.name, model, r, format, report, run);

  std::printf("cells          %zu (cell %.4g mm, alpha %.4g deg)\n", model.lattice.grid->size(), model.cell_mm,
              model.lattice.grid->geom.alpha_deg);
  std::printf("iterations     %zu\n", r.iterations.size());
  for (const auto& it : r.iterations)  // the report's iterations[].solver_stopped_early
    if (!it.solver_stopped_early.empty())
      std::printf("solver         iteration %d stopped early: %s\n", it.iteration,
                  it.solver_stopped_early.c_str());
  if (co.refine && !r.iterations.empty()) {
    int64_t acc[kNumRefineMoves] = {};
    for (const auto& it : r.iterations)
      for (int k = 0; k < kNumRefineMoves; ++k) acc[k] += it.refine.accepted[size_t(k)];
    std::printf("refine         %.3f s;", r.refine_seconds);
    for (int k = 0; k < kNumRefineMoves; ++k)
      std::printf(" %s %lld", refineMoveName(RefineMove(k)), static_cast<long long>(acc[k]));
    std::printf(" (accepted moves, all iterations)\n");
  }
  std::printf("distance (mm)  input %.3f | idealized %.3f | naive %.3f | dithered %.3f%s\n", r.input.distance_mm,
              r.idealized.distance_mm, r.naive.distance_mm, r.dithered.distance_mm,
              r.used_naive ? " (naive was better: used)" : "");
  const Eigen::Vector3d com =
      toInputFrame(Eigen::Vector3d(r.predicted.centreOfMass()), model.origin_mm);
  std::printf("com predicted  (%.3f, %.3f, %.3f) mm, measured on mesh differs by %.4f mm\n",
              com.x(), com.y(), com.z(), r.com_difference_mm);
  if (isSpinGoal(co.goal)) printSpinFigures(r, model.origin_mm);
  else std::printf("support margin %.3f mm (measured %.3f mm)\n", r.margin_mm, r.measured_margin_mm);
  std::printf("voids          %.6g mm^3 (%.1f%% of the body), %zu cavities, %zu void triangles\n",
              r.void_volume_mm3, 100 * r.void_volume_mm3 / model.body.v, r.voids.cavities, r.voids.triangles);
  if (!r.print_model.solid())
    std::printf("print model    infill %.3g, %d perimeters: printed %.6g mm^3 (uncarved %.6g mm^3), "
                "solid-model margin %.3f mm\n",
                co.print.infill_fraction, co.print.perimeters, r.predicted.v, r.print_body.base.v,
                signedMargin(r.contact.hull, r.solid_predicted.centreOfMass().head<2>()));
  std::printf("mesh           %zu triangles\n", r.mesh.triangles.size());
  if (model.base_cut_applied)
    std::printf("base cut       %.4g mm (plane z %.4g mm): removed %.6g mm^3, cap %.6g mm^2, %zu loops\n",
                model.base_cut.depth_mm, toInputFrame(model.base_cut.plane_z, model.origin_mm.z()),
                model.base_cut.removed_volume_mm3,
                model.base_cut.cap_area_mm2, model.base_cut.cap_loops);
  if (search)
    for (const auto& t : search->trials)
      std::printf("base cut try   %.3f mm %-9s margin %.3f mm%s\n", t.depth_mm, t.kind.c_str(),
                  t.margin_mm, t.reaches ? " (reaches)" : "");
  std::printf("time           %.2f s\n", total.seconds());
  std::printf("wrote          %s\n               %s\n               %s\n", out.mesh_path.c_str(),
              out.vdb_path.c_str(), out.json_path.c_str());
  if (co.goal == Goal::kStand && !r.goal_reached) {
    std::string help;
    char b[256];
    if (f.base_cut_auto) {
      std::snprintf(b, sizeof b, "; no base cut up to --max-base-cut %.3g mm reaches it", bs.max_cut_mm);
      help = b;
    } else if (hint && (hint->idealized_depth_mm || hint->solid_depth_mm)) {
      const double d = hint->idealized_depth_mm ? *hint->idealized_depth_mm : *hint->solid_depth_mm;
      const std::string solid =
          hint->solid_depth_mm
              ? formatText("the uncarved model stands after a %.3g mm cut", *hint->solid_depth_mm)
              : std::string("the uncarved model does not stand after any cut under the maximum");
      help = formatText(
          "; a base cut of at least %.3g mm would help (--base-cut auto finds the smallest; %s)",
          d, solid.c_str());
    } else if (hint) {
      std::snprintf(b, sizeof b, "; no base cut up to --max-base-cut %.3g mm would reach it",
                    bs.max_cut_mm);
      help = b;
    }
    std::fprintf(stderr,
                 "sfcarve: the model cannot be balanced by carving alone: best support margin %.3f mm "
                 "(required --min-margin %.3g mm); the best result was written%s\n",
                 r.margin_mm, co.min_margin_mm, help.c_str());
    return kExitGoalNotReached;
  }
  if (isSpinGoal(co.goal) && !r.goal_reached) {
    std::fprintf(stderr,
                 "sfcarve: the model cannot be made to spin by carving alone: %s; the best result "
                 "was written\n",
                 r.goal_message.c_str());
    return kExitGoalNotReached;
  }
  return kExitOk;
}

}  // namespace sfcarve::cli
