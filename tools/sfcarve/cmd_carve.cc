// sfcarve carve IN --goal stand -o OUTDIR : the whole pipeline, writing mesh + .vdb + JSON.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli_common.h"
#include "cli_run.h"
#include "goal_options.h"
#include "model_options.h"
#include "print_options.h"
#include "sfcarve/core/atomic_file.h"
#include "sfcarve/carve/base_cut_search.h"
#include "sfcarve/carve/carve.h"
#include "sfcarve/carve/orient_search.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/format_text.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/carve/report.h"

namespace sfcarve::cli {

int runCarve(int argc, char** argv, RunContext& run) {
  ModelFlags f;
  CarveOptions co;
  GoalFlags gf;
  std::string in, outdir, format = "stl", orient = "none";
  bool no_refine = false;
  PrintFlags pf;
  BaseCutSearchOptions bs;
  OrientSearchOptions os;
  po::options_description main(
      std::string("usage: sfcarve carve IN --goal stand -o OUTDIR [options]\n\n"
                  "Carves support-free voids so the printed model stands (or spins). Writes\n"
                  "OUTDIR/NAME.stl (outer surface + inward void shells), OUTDIR/NAME.vdb (grids\n"
                  "shell, cells, voids) and OUTDIR/NAME.json (report).\n\n") +
      kExitCodesHelp + "\noptions");
  main.add_options()("help,h", "show this help")
      ("input", po::value(&in), "input model (.obj .stl .ply .off .3mf, or .vdb level set)")
      ("output,o", po::value(&outdir), "output directory (created if missing)")
      ("format", po::value(&format)->default_value("stl"), "mesh format: stl | obj | 3mf")
      ("orient", po::value(&orient)->default_value("none"), "the pose it is carved and printed in (stand goal): none (as given) | settle (turned onto the face of its convex hull it comes to rest on when put down as given) | search (the given pose or a hull face within --max-tilt of down: the smallest tilt that stands); the outputs are in that pose, the report's `orient` gives the rotation")
      ("max-tilt", numberValue(&os.max_tilt_deg, 15.0), "--orient search: the hull faces whose outward normal is within this of straight down are tried, degrees")
      ("contact-eps", po::value(&co.contact_eps_mm), "height of the contact section above the lowest point, mm (default: half the first layer height)")
      ("max-base-cut", numberValue(&bs.max_cut_mm, 3.0), "largest cut tried by --base-cut auto and by the hint when the goal is not reached, mm")
      ("tmin", numberValue(&co.t_min_mm, 0.25), "minimum printable wall (perpendicular), mm")
      ("max-iter", po::value(&co.max_iterations)->default_value(5), "maximum solve+dither iterations")
      ("no-refine", po::bool_switch(&no_refine), "skip the post-dither refinement (local search on the exact energy)")
      ("samples-per-cell", po::value(&co.voids.samples_per_cell)->default_value(0, "auto"), "void SDF samples per cell edge (auto: 4 or 8 when that puts at least 1.5 samples across the thinnest wall, 2 tmin, else 16; the groups of voids whose own walls allow it are then meshed at 4)")
      ("adaptivity", numberValue(&co.voids.adaptivity, 0.0), "volumeToMesh adaptivity of the voids, [0, 1]");
  po::options_description all;
  all.add(main).add(gf.options()).add(modelOptions(f)).add(printOptions(pf));
  auto vm = parseArgs(argc, argv, all);
  if (vm.count("help")) {
    std::cout << all << "\n";
    return kExitOk;
  }
  if (in.empty()) throw Error(ErrorCode::kBadOptions, "no input file given (see --help)");
  if (outdir.empty()) throw Error(ErrorCode::kBadOptions, "no output directory given: use -o OUTDIR");
  if (vm.count("contact-eps") && !(co.contact_eps_mm >= 0))
    throw Error(ErrorCode::kBadOptions, "--contact-eps must be >= 0 mm");
  co.goal = gf.make(vm);
  const bool stand = gf.name() == "stand";
  if (orient == "settle") f.prepare.orient.mode = OrientMode::kSettle;
  else if (orient != "none" && orient != "search")
    throw Error(ErrorCode::kBadOptions,
                "--orient must be none, settle or search (got '" + orient + "')");
  if (orient != "search" && vm.count("max-tilt") && !vm["max-tilt"].defaulted())
    throw Error(ErrorCode::kBadOptions, "--max-tilt is an option of --orient search");
  if (orient != "none" && !stand)
    throw Error(ErrorCode::kBadOptions, "--orient " + orient + " is for --goal stand: --goal " +
                                            gf.name() + " is carved in the given orientation "
                                            "(use --up to turn the model)");
  co.refine = !no_refine;
  parseMeshFormat(format);
  checkModelFlags(f, vm);
  co.print = resolvePrintSettings(pf, vm);
  adaptToPrint(co.print, co.t_min_mm, f.prepare.lattice.alpha_deg, vm, &f.prepare, &co.print_notes);
  std::string err;
  if (!bs.IsValid(&err) || !os.IsValid(&err)) throw Error(ErrorCode::kBadOptions, err);
  if (f.base_cut_auto && !stand)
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
  std::optional<OrientSearchResult> posed;
  if (orient == "search") {
    // The pose first (a tilt keeps the model whole), then a base cut (orient_search.h).
    posed = f.base_cut_auto
                ? searchOrientationThenBaseCut(in, f.prepare, co, os, bs, &model, &r, &search, run)
                : searchOrientation(in, f.prepare, co, os, &model, &r, run);
    f.prepare.orient = OrientOptions{OrientMode::kRotation,
                                     posed->candidates[size_t(posed->chosen)].rotation};
    for (const auto& w : model.warnings) std::fprintf(stderr, "sfcarve: warning: %s\n", w.c_str());
  } else if (f.base_cut_auto) {
    search = searchBaseCut(in, f.prepare, co, bs, &model, &r, run);
    for (const auto& w : model.warnings) std::fprintf(stderr, "sfcarve: warning: %s\n", w.c_str());
  } else {
    model = prepare(in, f.prepare, run);
    for (const auto& w : model.warnings) std::fprintf(stderr, "sfcarve: warning: %s\n", w.c_str());
    run.progress(std::to_string(model.lattice.grid->size()) + " cells");
    r = carve(model, co, run);
  }
  if (stand && !r.goal_reached && !f.base_cut_auto) {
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
  if (search || hint || posed) {
    auto j = nlohmann::ordered_json::parse(report);
    if (search || hint)
      j[search ? "base_cut_search" : "base_cut_hint"] =
          nlohmann::ordered_json::parse(baseCutSearchJson(search ? *search : *hint, bs));
    if (posed) {
      j["orient"]["mode"] = "search";
      j["orient_search"] = nlohmann::ordered_json::parse(orientSearchJson(*posed, os));
    }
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
  for (const std::string& line : co.goal->summary(*r.objective, goalReport(r, model.origin_mm)))
    std::printf("%s\n", line.c_str());
  std::printf("voids          %.6g mm^3 (%.1f%% of the body), %zu cavities, %zu void triangles\n",
              r.void_volume_mm3, 100 * r.void_volume_mm3 / model.body.v, r.voids.cavities, r.voids.triangles);
  if (!r.print_model.solid())
    std::printf("print model    infill %.3g, %d perimeters: printed %.6g mm^3 (uncarved %.6g mm^3), "
                "solid-model margin %.3f mm\n",
                co.print.infill_fraction, co.print.perimeters, r.predicted.v, r.print_body.base.v,
                signedMargin(r.contact.hull, r.solid_predicted.centreOfMass().head<2>()));
  std::printf("mesh           %zu triangles\n", r.mesh.triangles.size());
  if (posed) {
    size_t solved = 0, carved = 0;
    for (const OrientCandidate& c : posed->candidates) {
      solved += c.idealized_margin_mm.has_value();
      carved += c.carved_margin_mm.has_value();
    }
    std::printf("orient search  %zu poses (the given one and the hull faces within %.3g deg of "
                "down): %zu solved, %zu carved\n",
                posed->candidates.size(), os.max_tilt_deg, solved, carved);
    for (size_t i = 0; i < posed->candidates.size(); ++i) {
      const OrientCandidate& c = posed->candidates[i];
      if (!c.idealized_margin_mm && !c.carved_margin_mm) continue;  // solid margin only
      const auto mm = [](const std::optional<double>& v) {
        return v ? formatText("%.3f", *v) : std::string("-");
      };
      std::printf("orient try     tilt %6.3f deg: solid %.3f, idealized %s, carved %s mm%s\n",
                  c.tilt_deg, c.solid_margin_mm, mm(c.idealized_margin_mm).c_str(),
                  mm(c.carved_margin_mm).c_str(), int(i) == posed->chosen ? " (chosen)" : "");
    }
  }
  if (model.orient.mode == OrientMode::kSettle) {
    const OrientResult& o = model.orient;
    if (!o.rotated())
      std::printf("orient         settle: rests as given (the centre of mass is %.3f mm inside "
                  "its hull face)\n", o.face_margin_mm);
    else
      std::printf("orient         settle: %zu tip%s, turned %.3f deg about (%.4f, %.4f, %.4f) "
                  "onto a hull face of %.4g mm^2, the centre of mass %.3f mm inside it\n",
                  o.steps.size(), o.steps.size() == 1 ? "" : "s", o.angle_deg, o.axis.x(), o.axis.y(), o.axis.z(),
                  o.face.area_mm2, o.face_margin_mm);
  }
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
  {  // How to print this result: the mass model it was carved for (README.md, "How to print").
    const PrintSettings& p = co.print;
    const char* m = out.mesh_path.c_str();
    std::string how;
    if (!r.goal_reached)
      how = stand ? "goal missed: do not print (it may fall), see README.md"
                  : "goal missed: do not print (it misses the " + gf.name() + " goal), see README.md";
    else if (!r.print_model.solid() && p.cura())
      how = formatText("in Cura: infill_sparse_density=%.6g, infill_pattern=%s, "
                       "infill_line_distance=%.4g, wall_line_count=%d, line_width=%.3g, "
                       "top_layers=%d, bottom_layers=%d, layer_height=%.3g (as carved; a 3MF "
                       "carries no Cura settings)",
                       p.infill_fraction * 100.0, p.fill_pattern.c_str(),
                       curaLinesPerLayer(p.fill_pattern) * p.extrusion_width_mm /
                           p.infill_fraction,
                       p.perimeters, p.extrusion_width_mm, p.top_solid_layers,
                       p.bottom_solid_layers, p.layer_height_mm);
    else if (!r.print_model.solid() && format == "3mf")
      how = formatText("slice %s as it is (it carries the %s infill, %d perimeters it was "
                       "carved for)", m, p.fillDensityPercent().c_str(), p.perimeters);
    else if (!r.print_model.solid())
      how = formatText("%s infill, %d perimeters, %d/%d solid layers, %.3g mm layers (as "
                       "carved), or carve with --format 3mf", p.fillDensityPercent().c_str(),
                       p.perimeters, p.top_solid_layers, p.bottom_solid_layers, p.layer_height_mm);
    else if (format == "3mf")
      how = formatText("slice %s as it is (it carries 100 %% infill); --infill F carves for "
                       "sparse infill", m);
    else
      how = "solid (100 % infill), or carve with --format 3mf; --infill F carves for sparse "
            "infill";
    std::printf("print          %s\n", how.c_str());
  }
  if (!r.goal_reached) {
    std::string help;
    if (stand && f.base_cut_auto) {
      help = formatText("; no base cut up to --max-base-cut %.3g mm reaches it", bs.max_cut_mm);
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
      help = formatText("; no base cut up to --max-base-cut %.3g mm would reach it", bs.max_cut_mm);
    }
    std::fprintf(stderr, "sfcarve: %s; the best result was written%s\n", r.goal_message.c_str(),
                 help.c_str());
    return kExitGoalNotReached;
  }
  return kExitOk;
}

}  // namespace sfcarve::cli
