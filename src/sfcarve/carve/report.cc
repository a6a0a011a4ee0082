#include "sfcarve/carve/report.h"

#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <tbb/parallel_invoke.h>

#include "sfcarve/core/atomic_file.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/huge_pages.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/io/vdb_io.h"
#include "sfcarve/core/version.h"

namespace sfcarve {
namespace {

nlohmann::ordered_json vec(const Eigen::VectorXd& v) {
  auto a = nlohmann::ordered_json::array();
  for (int i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

nlohmann::ordered_json stageJson(const StageFigure& f, const Eigen::Vector3d& origin) {
  nlohmann::ordered_json j;
  j["distance_mm"] = f.distance_mm;
  j["energy"] = f.energy;
  j["com_mm"] = vec(toInputFrame(f.com, origin));
  return j;
}

// What the predictions assume when the print model is not solid (print_model.h).
nlohmann::ordered_json printModelJson(const CarveOptions& opt, const CarveResult& r,
                                      const Eigen::Vector3d& origin) {
  using J = nlohmann::ordered_json;
  const PrintSettings& ps = opt.print;
  J j;
  j["assumes"] = ps.cura()
                    ? "FDM print as sliced by CuraEngine 4.13: walls around every contour (outer "
                      "surface and void walls), top/bottom skins under/over the outer surface and "
                      "at each void's lowest and highest points, sparse infill elsewhere"
                    : "FDM print as sliced by PrusaSlicer 2.5: perimeters around every contour "
                      "(outer surface and void walls), top/bottom skins under/over the outer "
                      "surface, sparse infill elsewhere";
  j["slicer"] = ps.slicer;
  j["infill_fraction"] = ps.infill_fraction;
  j["perimeters"] = ps.perimeters;
  j["extrusion_width_mm"] = ps.extrusion_width_mm;
  j["layer_height_mm"] = ps.layer_height_mm;
  j["top_solid_layers"] = ps.top_solid_layers;
  j["bottom_solid_layers"] = ps.bottom_solid_layers;
  j["fill_pattern"] = ps.fill_pattern;
  j["perimeter_thickness_mm"] = perimeterThicknessMm(ps);
  j["void_wall_solid_mm"] = r.print_model.wall_mm;
  j["void_wall_solid_lattice"] = r.print_model.wall_lat;
  j["skin_top_mm"] = topSkinMm(ps);
  j["skin_bottom_mm"] = bottomSkinMm(ps);
  j["sample_mm"] = r.print_body.sample_mm;
  j["uncarved_print"] = {{"volume_mm3", r.print_body.base.v},
                         {"com_mm",
                          vec(toInputFrame(Eigen::Vector3d(r.print_body.base.centreOfMass()),
                                           origin))},
                         {"solid_layer_volume_mm3", r.print_body.solid_layer.v},
                         {"perimeter_volume_mm3", r.print_body.perimeters.v}};
  j["printed_volume_mm3"] = r.predicted.v;
  j["solid_model"] = {{"com_mm", vec(toInputFrame(Eigen::Vector3d(r.solid_predicted.centreOfMass()),
                                                  origin))},
                      {"volume_mm3", r.solid_predicted.v},
                      {"support_margin_mm",
                       signedMargin(r.contact.hull, r.solid_predicted.centreOfMass().head<2>())}};
  J notes = J::array();
  for (const auto& n : opt.print_notes) notes.push_back(n);
  j["notes"] = notes;
  return j;
}

}  // namespace

nlohmann::ordered_json orientJson(const OrientResult& o, const Eigen::Vector3d& origin) {
  using J = nlohmann::ordered_json;
  J j;
  j["mode"] = orientModeName(o.mode);
  j["frame"] =
      "settled = rotation (input - pivot_mm) + pivot_mm; every position of this "
      "report and the outputs are in the settled frame (rotation transposed undoes it)";
  j["pivot_mm"] = vec(origin);
  J rows = J::array();
  for (int i = 0; i < 3; ++i) rows.push_back(vec(Eigen::Vector3d(o.rotation.row(i).transpose())));
  j["rotation"] = rows;
  j["axis"] = vec(o.axis);
  j["angle_deg"] = o.angle_deg;
  if (o.has_face)
    j["resting_face"] = {{"normal_input_frame", vec(o.face.normal)},
                         {"centroid_input_frame_mm", vec(toInputFrame(o.face.centroid, origin))},
                         {"area_mm2", o.face.area_mm2},
                         {"hull_vertices", o.face.vertices},
                         {"tilt_deg", o.face.tilt_deg},
                         {"com_margin_mm", o.face_margin_mm}};
  j["solid_com_mm"] = vec(toInputFrame(o.com_mm, origin));
  J tips = J::array();
  for (const TipStep& t : o.steps)
    tips.push_back({{"pivot", t.pivot},
                    {"point_mm", vec(toInputFrame(t.pivot_point, origin))},
                    {"axis", vec(t.axis)},
                    {"angle_deg", t.angle_deg}});
  if (o.mode == OrientMode::kSettle) j["tips"] = tips;
  j["hull"] = {{"vertices", o.hull_vertices}, {"faces", o.hull_faces}};
  return j;
}

std::string carveReportJson(const PrepareResult& model, const CarveOptions& opt, const CarveResult& r,
                            const std::string& input_path, bool timings) {
  using J = nlohmann::ordered_json;
  const Eigen::Vector3d& o = model.origin_mm;  // model frame -> input frame (prepare.h)
  J j;
  j["sfcarve_version"] = kVersion;
  j["input"] = input_path;
  j["goal"] = opt.goal->name();
  j["units"] = "mm";
  if (!o.isZero()) j["recentred_by_mm"] = vec(o);
  if (model.orient.mode != OrientMode::kNone) j["orient"] = orientJson(model.orient, o);
  const auto& g = model.lattice.grid->geom;
  j["lattice"] = {{"cell_mm", g.edge_mm}, {"alpha_deg", g.alpha_deg}, {"delta_mm", g.delta()},
                  {"voxel_mm", model.shell.voxel_mm}, {"cells", model.lattice.grid->size()},
                  {"carvable_volume_mm3", model.lattice.carvable_volume_mm3}};
  j["options"] = {{"t_min_mm", opt.t_min_mm}, {"tau_min", tauMinFromMm(g, opt.t_min_mm)},
                  {"contact_height_mm", opt.contactHeightMm()},
                  {"first_layer_height_mm", opt.print.first_layer_height_mm},
                  {"max_iterations", opt.max_iterations},
                  {"refine", opt.refine},
                  {"samples_per_cell", r.samples_per_cell}, {"adaptivity", opt.voids.adaptivity}};
  J contact;
  contact["ground_z_mm"] = toInputFrame(r.contact.ground_z, o.z());
  contact["centroid_mm"] = vec(toInputFrame(r.contact.centroid, o));
  contact["area_mm2"] = r.contact.area_mm2;
  J hull = J::array();
  for (const auto& p : r.contact.hull) hull.push_back(vec(toInputFrame(p, o)));
  contact["support_polygon_mm"] = hull;
  j["contact"] = contact;
  if (model.base_cut_applied)
    j["base_cut"] = {{"depth_mm", model.base_cut.depth_mm},
                     {"plane_z_mm", toInputFrame(model.base_cut.plane_z, o.z())},
                     {"removed_volume_mm3", model.base_cut.removed_volume_mm3},
                     {"cap_area_mm2", model.base_cut.cap_area_mm2},
                     {"cap_loops", model.base_cut.cap_loops}, {"cap_holes", model.base_cut.cap_holes}};
  j["target_mm"] = vec(toInputFrame(r.target, o));
  J its = J::array();
  for (const auto& it : r.iterations) {
    J e;
    e["iteration"] = it.iteration;
    e["free_cells"] = it.free_cells;
    e["continuous"] = stageJson(it.continuous, o);
    e["dithered"] = stageJson(it.dithered, o);
    e["ghosts"] = it.ghosts;
    e["cavities"] = it.cavities;
    e["opened_faces"] = it.opened_faces;
    e["refused_openings"] = it.refused;
    e["changed_cells"] = it.changed_cells;
    e["solver_iterations"] = it.solver_iterations;
    // Why the continuous solve stopped before converging (iteration or time limit, no valid
    // step), null when it converged.
    e["solver_stopped_early"] =
        it.solver_stopped_early.empty() ? J(nullptr) : J(it.solver_stopped_early);
    if (it.refined) {
      J rf;
      rf["unrefined"] = stageJson(it.unrefined, o);
      rf["energy_before"] = it.refine.energy_before;
      rf["energy_after"] = it.refine.energy_after;
      rf["passes"] = it.refine.passes;
      rf["full_passes"] = it.refine.full_passes;
      rf["local_passes"] = it.refine.local_passes;
      rf["cells_scored"] = it.refine.cells_scored;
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
                         {"closed", it.refine.compound_closed},
                         {"skipped", it.refine.compound_skipped},
                         {"skipped_cells", it.refine.compound_skipped_cells}};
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
  j["table2"] = {{"input", stageJson(r.input, o)}, {"idealized", stageJson(r.idealized, o)},
                 {"naive", stageJson(r.naive, o)}, {"dithered", stageJson(r.dithered, o)},
                 {"result_is_naive", r.used_naive}, {"result_is_uncarved", r.used_uncarved}};
  const std::string key = opt.goal->reportKey();
  if (!key.empty()) j[key] = opt.goal->report(*r.objective, goalReport(r, o));
  j["support_free"] = r.support_free;
  j["snapped_small_voids"] = r.snapped_small_voids;
  J pred;
  pred["com_mm"] = vec(toInputFrame(Eigen::Vector3d(r.predicted.centreOfMass()), o));
  pred["volume_mm3"] = r.predicted.v;
  j["predicted"] = pred;
  J meas;
  meas["com_mm"] = vec(toInputFrame(Eigen::Vector3d(r.measured.centreOfMass()), o));
  meas["volume_mm3"] = r.measured.v;
  meas["com_difference_mm"] = r.com_difference_mm;
  meas["support_margin_mm"] = r.measured_margin_mm;
  j["measured_on_mesh"] = meas;
  j["support_margin_mm"] = r.margin_mm;
  j["goal_reached"] = r.goal_reached;
  j["goal_message"] = r.goal_message;
  j["void_volume_mm3"] = r.void_volume_mm3;
  j["body_volume_mm3"] = model.body.v;
  const RepairResult& rp = model.repair;
  j["repair"] = {{"changed", rp.changed},
                 {"input_triangles", rp.input_triangles},
                 {"outer_triangles", model.outer.triangles.size()},
                 {"cancelled_triangles", rp.cancelled_triangles},
                 {"duplicate_triangles", rp.duplicate_triangles},
                 {"reoriented", rp.reoriented},
                 {"flipped_shells", rp.flipped_shells},
                 {"holes_filled", rp.holes_filled},
                 {"dropped_pieces", rp.dropped_pieces},
                 {"unions", rp.unions},
                 {"level_set_parts", rp.level_set_parts},
                 {"level_set_triangles", rp.level_set_triangles},
                 {"self_intersecting_kept", rp.self_intersecting_kept}};
  j["mass_saved_fraction"] = r.mass_saved;
  j["mesh"] = {{"triangles", r.mesh.triangles.size()}, {"void_triangles", r.voids.triangles},
               {"void_shells", r.voids.shells}, {"cavities", r.voids.cavities},
               {"carved_cells", r.voids.carved_cells},
               {"void_triangles_per_carved_cell",
                r.voids.carved_cells ? double(r.voids.triangles) / double(r.voids.carved_cells) : 0.0},
               {"max_vertex_deviation_samples", r.voids.max_deviation_samples},
               {"void_mesh_closed", r.voids.closed}, {"adaptivity_fallbacks", r.voids.fallbacks},
               {"colours", r.voids.colours}, {"coarse_colours", r.voids.coarse_colours},
               {"grid_samples_per_cell", r.voids.grid_samples_per_cell},
               {"outer_rebuilt", model.outer_rebuilt}};
  if (timings)
    j["seconds"] = {{"read", model.read_seconds}, {"shell", model.shell.seconds},
                    {"lattice", model.lattice.seconds}, {"solve", r.solve_seconds},
                    {"dither", r.dither_seconds}, {"refine", r.refine_seconds}, {"voids_fill", r.voids.fill_seconds},
                    {"voids_mesh", r.voids.mesh_seconds}, {"carve_total", r.total_seconds}};
  if (timings) j["malloc_huge_pages"] = mallocHugePages();  // huge_pages.h
  if (!r.print_model.solid()) j["print_model"] = printModelJson(opt, r, o);
  J warn = J::array();
  for (const auto& w : model.warnings) warn.push_back(w);
  j["warnings"] = warn;
  return j.dump(2) + "\n";
}

CarveOutputs writeCarveOutputs(const std::string& dir, const std::string& name, const PrepareResult& model,
                               const CarveResult& r, const std::string& fmt_name, const std::string& report,
                               const RunContext& run) {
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
  const TemporaryFileGuard partials(run, {finals[0] + part, finals[1] + part, finals[2] + part});
  auto cleanup = [&]() {
    for (const auto& f : finals) fs::remove(f + part, ec);
  };
  try {
    // A 3MF carries the print settings the sparse-infill prediction assumes (solid: as before).
    // Everything is written in the input frame (model frame + origin_mm, prepare.h).
    // The mesh and the grids are independent files: written concurrently (each write is
    // mostly serial: encoding, compression, the write itself); the bytes do not depend on it.
    const Eigen::Vector3d& o = model.origin_mm;
    const PrintSettings ps = r.print_model.solid() ? PrintSettings() : r.print;
    tbb::parallel_invoke(
        [&] {
          if (o.isZero()) writeMesh(out.mesh_path + part, r.mesh, fmt, ps, run);
          else writeMesh(out.mesh_path + part, toInputFrame(r.mesh, o), fmt, ps, run);
        },
        [&] {
          openvdb::GridPtrVec grids;
          grids.push_back(inInputFrame(model.shell.interior, o));
          grids.push_back(makeCellsGrid(r.structure, o));
          if (r.voids.grid) grids.push_back(inInputFrame(r.voids.grid, o));
          openvdb::MetaMap meta;
          addLatticeMetadata(meta, model.lattice.grid->geom, o);
          writeVdb(out.vdb_path + part, grids, meta, run);
        });
    writeAtomically(out.json_path + part, [&](const std::string& tmp) {
      std::ofstream f(tmp, std::ios::binary);
      f << report;
      if (!f) throwError(ErrorCode::kIo, "cannot write '" + out.json_path + "'");
    }, run);
    // The three renames together: a cancel (or a watchdog removing the temporaries) comes
    // before all of them or after all of them.
    const std::unique_lock<std::mutex> lock = run.lockTemporaries();
    run.throwIfCancelled();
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
