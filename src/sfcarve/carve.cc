#include "sfcarve/carve.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "sfcarve/atomic_file.h"
#include "sfcarve/error.h"
#include "sfcarve/integrals.h"
#include "sfcarve/mesh_io.h"
#include "sfcarve/solve.h"
#include "sfcarve/support.h"
#include "sfcarve/vdb_io.h"

namespace sfcarve {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

StageFigure figureOf(const Moments& m, const ObjectiveSpec& spec, const Eigen::Vector2d& target) {
  StageFigure f;
  f.com = m.centreOfMass();
  f.distance_mm = (f.com.head<2>() - target).norm();
  f.energy = energy(m, spec);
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
  if (!(t_min_mm > 0) || !std::isfinite(t_min_mm)) return fail("--tmin must be > 0 mm");
  if (!(contact_eps_mm >= 0) || !std::isfinite(contact_eps_mm)) return fail("--contact-eps must be >= 0 mm");
  if (max_iterations < 1) return fail("--max-iter must be >= 1");
  if (!(tau_start > 0 && tau_start < 0.5)) return fail("tau_start must be in (0, 0.5)");
  if (solver_iterations < 1) return fail("solver iterations must be >= 1");
  if (refine_max_passes < 1) return fail("refine_max_passes must be >= 1");
  if (num_threads < 1) return fail("threads must be >= 1");
  if (!(min_void_samples >= 0)) return fail("min_void_samples must be >= 0");
  if (target && !(std::isfinite(target->x()) && std::isfinite(target->y())))
    return fail("--target must be two finite numbers X,Y in mm");
  if (voids.samples_per_cell == 0) {
    VoidMeshOptions v = voids;
    v.samples_per_cell = 4;
    return v.IsValid(error);
  }
  return voids.IsValid(error);
}

CarveResult carve(const PrepareResult& model, const CarveOptions& opt, const ProgressCallback& progress) {
  std::string err;
  if (!opt.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  const auto t_total = Clock::now();
  auto say = [&](const std::string& m) {
    if (progress) progress(m);
  };
  CarveResult r;
  const auto grid = std::const_pointer_cast<const CellGrid>(model.lattice.grid);
  const size_t n = grid->size();
  r.contact = contactRegion(model.outer, ContactOptions{opt.contact_eps_mm});
  r.target = opt.target ? *opt.target : r.contact.centroid;
  r.spin_point = Eigen::Vector3d(r.target.x(), r.target.y(), r.contact.ground_z);

  SolveOptions so;
  so.goal = opt.goal;
  so.target = r.target;
  so.spin_point = r.spin_point;
  so.w_spin = opt.w_spin;
  so.w_com = opt.w_com;
  so.w_axis = opt.w_axis;
  so.tau_start = opt.tau_start;
  so.max_iterations = opt.solver_iterations;
  so.num_threads = opt.num_threads;
  const ObjectiveSpec spec = so.objective();

  const double tau_min = tauMinFromMm(grid->geom, opt.t_min_mm);
  if (!(tau_min < 0.5))
    throwError(ErrorCode::kBadOptions, "--tmin is thicker than half a cell: use a larger --cell");
  DitherOptions dopt;
  dopt.tau_min = tau_min;
  VoidMeshOptions vopt = opt.voids;
  if (vopt.samples_per_cell <= 0) vopt.samples_per_cell = autoSamplesPerCell(tau_min);
  r.samples_per_cell = vopt.samples_per_cell;
  const double min_width = opt.min_void_samples / vopt.samples_per_cell;
  auto evaluate = [&](const Structure& s) { return figureOf(model.body - voidMoments(s), spec, r.target); };

  r.input = figureOf(model.body, spec, r.target);
  std::vector<double> tau;
  DitherResult prev;
  bool have_prev = false;
  Structure best;
  double best_energy = std::numeric_limits<double>::infinity();
  StageFigure best_fig;
  for (int it = 1; it <= opt.max_iterations; ++it) {
    IterationRecord rec;
    rec.iteration = it;
    SolveInput in;
    in.body = model.body;
    in.grid = grid;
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
    const SolveResult sr = solveContinuous(in, so);
    rec.solve_seconds = sr.seconds;
    rec.solver_iterations = sr.iterations;
    r.solve_seconds += sr.seconds;
    rec.continuous = evaluate(sr.structure);
    tau = sr.tau;
    std::vector<double> dtau = sr.tau;
    if (have_prev)
      for (size_t c = 0; c < n; ++c)
        if (prev.cavity[c] >= 0) dtau[c] = 0.0;  // fixed cavity cells stay open
    if (it == 1) {
      r.idealized = rec.continuous;
      DitherOptions nopt = dopt;
      nopt.naive = true;
      DitherResult nr = dither(grid, dtau, nopt);
      const size_t naive_snapped = snapSmallVoids(&nr.structure, tau_min, min_width);
      r.naive = evaluate(nr.structure);
      if (r.naive.energy < best_energy) {
        best_energy = r.naive.energy;
        best = nr.structure;
        best_fig = r.naive;
        r.snapped_small_voids = naive_snapped;
        r.used_naive = true;
      }
    }
    say("iteration " + std::to_string(it) + ": dithering");
    DitherResult dr = dither(grid, dtau, dopt, have_prev ? &prev : nullptr);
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
      rec.refine = refine(model.body, spec, &dr, ro);  // also recomputes dr.cavity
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
  r.structure = std::move(best);
  r.dithered = best_fig;
  r.support_free = isSupportFree(r.structure);
  if (!r.support_free) throwError(ErrorCode::kInternal, "internal error: the carved structure is not support-free");
  const Moments voids = voidMoments(r.structure);
  r.predicted = model.body - voids;
  r.void_volume_mm3 = voids.v;
  r.mass_saved = voids.v / model.body.v;
  r.margin_mm = signedMargin(r.contact.hull, r.predicted.centreOfMass().head<2>());
  r.goal_reached = opt.goal == Goal::kStand ? r.margin_mm > 0 : true;

  say("meshing voids");
  const auto t_mesh = Clock::now();
  r.voids = meshVoids(r.structure, vopt);
  r.mesh = model.outer;
  r.mesh.append(r.voids.mesh);
  r.measured = meshMoments(r.mesh);
  r.com_difference_mm = (r.measured.centreOfMass() - r.predicted.centreOfMass()).norm();
  r.measured_margin_mm = signedMargin(r.contact.hull, r.measured.centreOfMass().head<2>());
  r.mesh_seconds = since(t_mesh);
  r.total_seconds = since(t_total);
  return r;
}

static nlohmann::ordered_json vec(const Eigen::VectorXd& v) {
  auto a = nlohmann::ordered_json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

static nlohmann::ordered_json stageJson(const StageFigure& f) {
  nlohmann::ordered_json j;
  j["distance_mm"] = f.distance_mm;
  j["energy"] = f.energy;
  j["com_mm"] = vec(f.com);
  return j;
}

std::string carveReportJson(const PrepareResult& model, const CarveOptions& opt, const CarveResult& r,
                            const std::string& input_path, bool timings) {
  using J = nlohmann::ordered_json;
  J j;
  j["sfcarve_version"] = "0.1.0";
  j["input"] = input_path;
  j["goal"] = opt.goal == Goal::kStand ? "stand" : "spin";
  j["units"] = "mm";
  const auto& g = model.lattice.grid->geom;
  j["lattice"] = {{"cell_mm", g.edge_mm}, {"alpha_deg", g.alpha_deg}, {"delta_mm", g.delta()},
                  {"voxel_mm", model.shell.voxel_mm}, {"cells", model.lattice.grid->size()},
                  {"carvable_volume_mm3", model.lattice.carvable_volume_mm3}};
  j["options"] = {{"t_min_mm", opt.t_min_mm}, {"tau_min", tauMinFromMm(g, opt.t_min_mm)},
                  {"contact_eps_mm", opt.contact_eps_mm}, {"max_iterations", opt.max_iterations},
                  {"refine", opt.refine},
                  {"samples_per_cell", r.samples_per_cell}, {"adaptivity", opt.voids.adaptivity}};
  J contact;
  contact["ground_z_mm"] = r.contact.ground_z;
  contact["centroid_mm"] = vec(r.contact.centroid);
  contact["area_mm2"] = r.contact.area_mm2;
  J hull = J::array();
  for (const auto& p : r.contact.hull) hull.push_back(vec(p));
  contact["support_polygon_mm"] = hull;
  j["contact"] = contact;
  j["target_mm"] = vec(r.target);
  J its = J::array();
  for (const auto& it : r.iterations) {
    J e;
    e["iteration"] = it.iteration;
    e["free_cells"] = it.free_cells;
    e["continuous"] = stageJson(it.continuous);
    e["dithered"] = stageJson(it.dithered);
    e["ghosts"] = it.ghosts;
    e["cavities"] = it.cavities;
    e["opened_faces"] = it.opened_faces;
    e["refused_openings"] = it.refused;
    e["changed_cells"] = it.changed_cells;
    e["solver_iterations"] = it.solver_iterations;
    if (it.refined) {
      J rf;
      rf["unrefined"] = stageJson(it.unrefined);
      rf["energy_before"] = it.refine.energy_before;
      rf["energy_after"] = it.refine.energy_after;
      rf["passes"] = it.refine.passes;
      rf["moves_tried"] = it.refine.moves_tried;
      rf["moves_accepted"] = it.refine.moves_accepted;
      J acc, ref;
      for (int k = 0; k < kNumRefineMoves; ++k) {
        acc[refineMoveName(RefineMove(k))] = it.refine.accepted[size_t(k)];
        ref[refineMoveName(RefineMove(k))] = it.refine.refused_support[size_t(k)];
      }
      rf["accepted"] = acc;
      rf["refused_support"] = ref;
      rf["compound"] = J{{"tried", it.refine.compound_tried},
                         {"accepted", it.refine.compound_accepted},
                         {"opened", it.refine.compound_opened},
                         {"closed", it.refine.compound_closed}};
      if (timings) rf["seconds"] = it.refine.seconds;
      e["refine"] = rf;
    }
    if (timings) {
      e["solve_seconds"] = it.solve_seconds;
      e["dither_seconds"] = it.dither_seconds;
    }
    its.push_back(e);
  }
  j["iterations"] = its;
  j["table2"] = {{"input", stageJson(r.input)}, {"idealized", stageJson(r.idealized)},
                 {"naive", stageJson(r.naive)}, {"dithered", stageJson(r.dithered)},
                 {"result_is_naive", r.used_naive}};
  j["support_free"] = r.support_free;
  j["snapped_small_voids"] = r.snapped_small_voids;
  J pred;
  pred["com_mm"] = vec(r.predicted.centreOfMass());
  pred["volume_mm3"] = r.predicted.v;
  j["predicted"] = pred;
  J meas;
  meas["com_mm"] = vec(r.measured.centreOfMass());
  meas["volume_mm3"] = r.measured.v;
  meas["com_difference_mm"] = r.com_difference_mm;
  meas["support_margin_mm"] = r.measured_margin_mm;
  j["measured_on_mesh"] = meas;
  j["support_margin_mm"] = r.margin_mm;
  j["goal_reached"] = r.goal_reached;
  j["void_volume_mm3"] = r.void_volume_mm3;
  j["body_volume_mm3"] = model.body.v;
  j["mass_saved_fraction"] = r.mass_saved;
  j["mesh"] = {{"triangles", r.mesh.triangles.size()}, {"void_triangles", r.voids.triangles},
               {"void_shells", r.voids.shells}, {"cavities", r.voids.cavities},
               {"carved_cells", r.voids.carved_cells},
               {"void_triangles_per_carved_cell",
                r.voids.carved_cells ? double(r.voids.triangles) / double(r.voids.carved_cells) : 0.0},
               {"max_vertex_deviation_samples", r.voids.max_deviation_samples},
               {"void_mesh_closed", r.voids.closed}, {"adaptivity_fallbacks", r.voids.fallbacks},
               {"outer_rebuilt", model.outer_rebuilt}};
  if (timings)
    j["seconds"] = {{"read", model.read_seconds}, {"shell", model.shell.seconds},
                    {"lattice", model.lattice.seconds}, {"solve", r.solve_seconds},
                    {"dither", r.dither_seconds}, {"refine", r.refine_seconds}, {"voids_fill", r.voids.fill_seconds},
                    {"voids_mesh", r.voids.mesh_seconds}, {"carve_total", r.total_seconds}};
  J warn = J::array();
  for (const auto& w : model.warnings) warn.push_back(w);
  j["warnings"] = warn;
  return j.dump(2) + "\n";
}

CarveOutputs writeCarveOutputs(const std::string& dir, const std::string& name, const PrepareResult& model,
                               const CarveResult& r, const std::string& fmt_name, const std::string& report) {
  namespace fs = std::filesystem;
  const MeshFormat fmt = parseMeshFormat(fmt_name);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throwError(ErrorCode::kIo, "cannot create output directory '" + dir + "'");
  CarveOutputs out;
  out.mesh_path = (fs::path(dir) / (name + extensionOf(fmt))).string();
  out.vdb_path = (fs::path(dir) / (name + ".vdb")).string();
  out.json_path = (fs::path(dir) / (name + ".json")).string();
  const std::string part = ".partial";
  const std::vector<std::string> finals{out.mesh_path, out.vdb_path, out.json_path};
  auto cleanup = [&]() {
    for (const auto& f : finals) fs::remove(f + part, ec);
  };
  try {
    writeMesh(out.mesh_path + part, r.mesh, fmt);
    openvdb::GridPtrVec grids;
    grids.push_back(model.shell.interior);
    grids.push_back(makeCellsGrid(r.structure));
    if (r.voids.grid) grids.push_back(r.voids.grid);
    openvdb::MetaMap meta;
    addLatticeMetadata(meta, model.lattice.grid->geom);
    writeVdb(out.vdb_path + part, grids, meta);
    writeAtomically(out.json_path + part, [&](const std::string& tmp) {
      std::ofstream f(tmp, std::ios::binary);
      f << report;
      if (!f) throwError(ErrorCode::kIo, "cannot write '" + out.json_path + "'");
    });
    for (const auto& f : finals) {
      fs::rename(f + part, f, ec);
      if (ec) throwError(ErrorCode::kIo, "cannot write '" + f + "': " + ec.message());
    }
  } catch (...) {
    cleanup();
    throw;
  }
  return out;
}

}  // namespace sfcarve
