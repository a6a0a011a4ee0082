// The text and JSON forms of a VerifyReport.
#include "sfcarve/check/verify_report.h"

#include <cstdio>

namespace sfcarve {

std::string defectFailure(const char* name, const DefectStats& s) {
  std::string out = formatText("%s: %zu regions in %zu layers (%.4g mm^2)", name, s.regions,
                               s.layers, s.area_mm2);
  if (!s.worst.empty()) {
    const auto& w = s.worst[0];
    out += formatText(", worst layer %d at z %.3f mm, xy (%.2f, %.2f)", w.layer, w.z_mm,
                      w.largest.centroid_mm.x(), w.largest.centroid_mm.y());
  }
  return out;
}

namespace {

nlohmann::json vec(const Eigen::Vector2d& v) { return nlohmann::json::array({v.x(), v.y()}); }
nlohmann::json vec(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}
// A 3x3 matrix as the array of its rows (so "principal_axes_columns" holds the rows of the
// matrix whose columns are the axes).
nlohmann::json mat(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back(vec(Eigen::Vector3d(m.row(r).transpose())));
  return j;
}

nlohmann::json defectsJson(const DefectStats& s) {
  nlohmann::json j;
  j["regions"] = s.regions;
  j["layers"] = s.layers;
  j["area_mm2"] = s.area_mm2;
  nlohmann::json w = nlohmann::json::array();
  for (const auto& d : s.worst) {
    w.push_back({{"layer", d.layer},
                 {"z_mm", d.z_mm},
                 {"regions", d.regions},
                 {"area_mm2", d.area_mm2},
                 {"largest",
                  {{"area_mm2", d.largest.area_mm2},
                   {"centroid_mm", vec(d.largest.centroid_mm)},
                   {"bbox_lo_mm", vec(d.largest.lo_mm)},
                   {"bbox_hi_mm", vec(d.largest.hi_mm)}}}});
  }
  j["worst_layers"] = w;
  return j;
}

std::string defectLine(const char* name, const DefectStats& s) {
  std::string out = formatText("  %-28s %zu regions in %zu layers, %.4g mm^2", name, s.regions,
                               s.layers, s.area_mm2);
  if (!s.worst.empty()) {
    const auto& w = s.worst[0];
    out += formatText("; worst layer %d (z %.3f mm): %.4g mm^2 at (%.2f, %.2f)", w.layer, w.z_mm,
                      w.area_mm2, w.largest.centroid_mm.x(), w.largest.centroid_mm.y());
  }
  return out + "\n";
}

}  // namespace

nlohmann::json VerifyReport::toJson() const {
  nlohmann::json j;
  j["passed"] = passed();
  j["failures"] = failures;
  j["options"] = {{"layer_mm", options.layer_mm},
                  {"max_overhang_deg", options.max_overhang_deg},
                  {"pixel_mm", options.pixel_mm},
                  {"stand", options.stand},
                  {"spin", options.spin},
                  {"contact_eps_mm", options.contact_eps_mm},
                  {"max_spin_energy", options.max_spin_energy},
                  {"max_axis_angle_deg", options.max_axis_angle_deg},
                  {"max_com_offset_mm", options.max_com_offset_mm},
                  {"spin_axis", options.spin_axis}};
  nlohmann::json shells = nlohmann::json::array();
  for (const auto& s : topology.shells)
    shells.push_back({{"triangles", s.triangles},
                      {"signed_volume_mm3", s.signed_volume_mm3},
                      {"is_void", s.is_void}});
  j["topology"] = {{"vertices", topology.vertices},
                   {"triangles", topology.triangles},
                   {"closed", topology.closed},
                   {"oriented", topology.oriented},
                   {"boundary_edges", topology.boundary_edges},
                   {"nonmanifold_edges", topology.nonmanifold_edges},
                   {"misoriented_edges", topology.misoriented_edges},
                   {"degenerate_triangles", topology.degenerate_triangles},
                   {"shells", topology.shells.size()},
                   {"void_shells", topology.void_shells},
                   {"shell_list", shells}};
  j["mass"] = {{"volume_mm3", mass.volume_mm3},
               {"centre_of_mass_mm", vec(mass.centre_of_mass)},
               {"inertia_mm5", mat(mass.inertia)},
               {"principal_moments_mm5", vec(mass.principal_moments)},
               {"principal_axes_columns", mat(mass.principal_axes)}};
  j["print"] = {{"layers", print.layers},
                {"z_min_mm", print.z_min_mm},
                {"z_max_mm", print.z_max_mm},
                {"grid_origin_mm", vec(print.grid_origin_mm)},
                {"grid_pixels", {print.grid_width, print.grid_height}},
                {"overhang_limit_mm", print.overhang_limit_mm},
                {"islands_over_voids", defectsJson(print.islands_void)},
                {"overhang_over_voids", defectsJson(print.overhang_void)},
                {"islands_external", defectsJson(print.islands_external)},
                {"overhang_external", defectsJson(print.overhang_external)}};
  if (has_stand) {
    nlohmann::json poly = nlohmann::json::array();
    for (const auto& q : stand.support_polygon) poly.push_back(vec(q));
    j["stand"] = {{"ground_z_mm", stand.ground_z_mm},
                  {"support_polygon_mm", poly},
                  {"support_area_mm2", stand.support_area_mm2},
                  {"contact_centre_mm", vec(stand.contact_centre_mm)},
                  {"com_xy_mm", vec(stand.com_xy_mm)},
                  {"margin_mm", stand.margin_mm},
                  {"stands", stand.stands}};
  }
  if (has_float) {
    j["float"] = nlohmann::json::parse(floatFiguresJson(floating).dump());
    j["float"]["min_gm_mm"] = min_gm_mm;
    j["float"]["tol_mm"] = options.float_tol_mm;
    j["float"]["density_g_cm3"] = options.float_options.density_g_cm3;
    j["float"]["fluid_density_g_cm3"] = options.float_options.fluid_density_g_cm3;
  }
  if (has_spin) {
    j["spin"] = {{"pointed_bottom", spin.pointed},
                 {"spin_point_mm", vec(spin.spin_point_mm)},
                 {"axis", spin.axis == 0 ? "x" : spin.axis == 1 ? "y" : "z"},
                 {"axis_point_mm", vec(spin.axis_point_mm)},
                 {"axis_angle_deg", spin.axis_angle_deg},
                 {"com_offset_mm", spin.com_offset_mm},
                 {"e_spin", spin.e_spin},
                 {"e_axis", spin.e_axis}};
  }
  return j;
}

std::string VerifyReport::summary() const {
  std::string s;
  s += formatText("topology: %zu vertices, %zu triangles, %zu shells (%zu voids); %s, %s\n",
                  topology.vertices, topology.triangles, topology.shells.size(),
                  topology.void_shells, topology.closed ? "closed" : "NOT closed",
                  topology.oriented ? "oriented" : "NOT oriented");
  if (!topology.closed || !topology.oriented)
    s +=
        formatText("  boundary edges %zu, non-manifold edges %zu, misoriented edges %zu\n",
                   topology.boundary_edges, topology.nonmanifold_edges, topology.misoriented_edges);
  const auto& c = mass.centre_of_mass;
  s += formatText("mass: volume %.6g mm^3, centre of mass (%.4f, %.4f, %.4f) mm\n", mass.volume_mm3,
                  c.x(), c.y(), c.z());
  s += formatText("  principal moments %.6g %.6g %.6g mm^5 (unit density)\n",
                  mass.principal_moments(0), mass.principal_moments(1), mass.principal_moments(2));
  s += formatText(
      "print: %d layers of %.3g mm, z %.3f..%.3f mm, %d x %d pixels of %.3g mm, "
      "overhang limit %.3f mm per layer\n",
      print.layers, options.layer_mm, print.z_min_mm, print.z_max_mm, print.grid_width,
      print.grid_height, options.pixel_mm, print.overhang_limit_mm);
  s += defectLine("islands over voids:", print.islands_void);
  s += defectLine("overhang over voids:", print.overhang_void);
  s += defectLine("islands outside (info):", print.islands_external);
  s += defectLine("outer overhang (info):", print.overhang_external);
  if (has_stand)
    s += formatText(
        "stand: support polygon %zu points, %.4g mm^2; com (%.3f, %.3f), margin %.3f mm: %s\n",
        stand.support_polygon.size(), stand.support_area_mm2, stand.com_xy_mm.x(),
        stand.com_xy_mm.y(), stand.margin_mm, stand.stands ? "stands" : "FALLS");
  if (has_spin)
    s += formatText(
        "spin: about %s through (%.3f, %.3f, %.3f)%s, largest principal axis %.3f deg from it, "
        "com offset %.4f mm, E_spin %.5f, E_axis %.3g\n",
        spin.axis == 0 ? "x" : spin.axis == 1 ? "y" : "z", spin.axis_point_mm.x(),
        spin.axis_point_mm.y(), spin.axis_point_mm.z(),
        spin.axis == 2 && spin.pointed ? " (pointed)" : "", spin.axis_angle_deg,
        spin.com_offset_mm, spin.e_spin, spin.e_axis);
  if (has_float)
    s += formatText(
        "float: %.4g g, %s; waterline %.3f mm (draft %.3f mm), heel-free offset %.4f mm, "
        "GM %.3f mm (min %.3g mm), righting arm positive %s\n",
        floating.mass_g, floating.floats ? "floats" : "SINKS", floating.waterline_z_mm,
        floating.draft_mm, floating.heel_offset_mm, floating.gm_mm, min_gm_mm,
        floating.vanishing_deg ? formatText("up to %.0f deg", *floating.vanishing_deg).c_str()
                               : "to 90 deg");
  if (passed()) {
    s += "PASS\n";
  } else {
    s += "FAIL\n";
    for (const auto& f : failures) s += "  - " + f + "\n";
  }
  return s;
}

}  // namespace sfcarve
