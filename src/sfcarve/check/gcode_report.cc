// The options' check, the file reader, segment moments and the JSON and text forms of a
// GcodeResult (see gcode.h).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "sfcarve/core/format_text.h"
#include "sfcarve/check/gcode.h"
#include "sfcarve/check/detail/spin_limits.h"
#include "sfcarve/core/error.h"

namespace sfcarve {
namespace {

nlohmann::json vec(const Eigen::Vector2d& v) { return {v.x(), v.y()}; }
nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json mat(const Eigen::Matrix3d& m) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) j.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return j;
}

}  // namespace

nlohmann::json GcodeResult::toJson() const {
  nlohmann::json j;
  j["slicer"] = slicer;
  j["object_rule"] = object_rule;
  j["warnings"] = warnings;
  j["filament_mm"] = filament_mm;
  j["filament_diameter_mm"] = filament_diameter_mm;
  j["volume_mm3"] = volume_mm3;
  j["centre_of_mass_mm"] = vec(centre_of_mass);
  j["inertia_mm5"] = mat(inertia);
  j["principal_moments_mm5"] = vec(principal_moments);
  j["principal_axes"] = mat(principal_axes);
  j["bounds_mm"] = {vec(lo), vec(hi)};
  j["stats"] = {{"lines", stats.lines},
                {"moves", stats.moves},
                {"arcs", stats.arcs},
                {"extrusions", stats.extrusions},
                {"excluded_extrusions", stats.excluded_extrusions},
                {"excluded_filament_mm", stats.excluded_filament_mm},
                {"retractions", stats.retractions},
                {"retracted_filament_mm", stats.retracted_filament_mm},
                {"layers", stats.layers}};
  nlohmann::json poly = nlohmann::json::array();
  for (const auto& q : footprint) poly.push_back(vec(q));
  j["first_layer"] = {{"nozzle_z_mm", first_layer_nozzle_z_mm},
                      {"segments", first_layer_segments},
                      {"footprint_mm", poly},
                      {"footprint_area_mm2", footprint_area_mm2},
                      {"footprint_centroid_mm", vec(footprint_centroid)}};
  if (has_stand) j["stand"] = {{"margin_mm", margin_mm}, {"stands", stands},
                               {"min_margin_mm", options.min_margin_mm}};
  if (has_spin)
    j["spin"] = {{"pointed_bottom", pointed},
                 {"axis", std::string(1, char('x' + spin_axis))},
                 {"axis_point_mm", vec(axis_point)},
                 {"spin_point_mm", vec(spin_point)},
                 {"axis_angle_deg", axis_angle_deg},
                 {"com_offset_mm", com_offset_mm},
                 {"e_spin", e_spin},
                 {"e_axis", e_axis},
                 {"max_spin_energy", options.max_spin_energy},
                 {"max_axis_angle_deg", options.max_axis_angle_deg},
                 {"max_com_offset_mm", options.max_com_offset_mm}};
  j["passed"] = passed();
  j["failures"] = failures;
  return j;
}

std::string GcodeResult::summary() const {
  std::string s;
  s += "slicer: " + slicer + "; the object is: " + object_rule + "\n";
  for (const auto& w : warnings) s += "warning: " + w + "\n";
  s += formatText("filament: %.2f mm (%.6g mm^3 at %.3g mm diameter), %zu extrusions in %zu layers; "
           "left out %zu extrusions (%.2f mm outside the object), %zu retractions\n",
           filament_mm, volume_mm3, filament_diameter_mm, stats.extrusions, stats.layers,
           stats.excluded_extrusions, stats.excluded_filament_mm, stats.retractions);
  s += formatText("mass: centre of mass (%.4f, %.4f, %.4f) mm, principal moments %.6g %.6g %.6g mm^5\n",
           centre_of_mass.x(), centre_of_mass.y(), centre_of_mass.z(), principal_moments.x(),
           principal_moments.y(), principal_moments.z());
  s += formatText("first layer: nozzle z %.3f mm, %zu extrusions, footprint %zu points, %.4g mm^2, "
           "centroid (%.3f, %.3f)\n",
           first_layer_nozzle_z_mm, first_layer_segments, footprint.size(), footprint_area_mm2,
           footprint_centroid.x(), footprint_centroid.y());
  if (has_stand)
    s += formatText("stand: com (%.3f, %.3f), margin %.3f mm: %s\n", centre_of_mass.x(),
             centre_of_mass.y(), margin_mm, stands ? "stands" : "FALLS");
  if (has_spin && spin_axis == 2)
    s += formatText("spin: spin point (%.3f, %.3f)%s, axis %.3f deg from z, com offset %.4f mm, "
             "E_spin %.5f, E_axis %.3g\n",
             spin_point.x(), spin_point.y(), pointed ? " (pointed)" : "", axis_angle_deg,
             com_offset_mm, e_spin, e_axis);
  else if (has_spin)
    s += formatText("spin: axis %c through (%.3f, %.3f, %.3f), largest axis %.3f deg from it, "
             "com offset %.4f mm, E_spin %.5f, E_axis %.3g\n",
             char('x' + spin_axis), axis_point.x(), axis_point.y(), axis_point.z(),
             axis_angle_deg, com_offset_mm, e_spin, e_axis);
  if (passed()) {
    s += "verdict: PASS\n";
  } else {
    s += "verdict: FAIL\n";
    for (const auto& f : failures) s += "  - " + f + "\n";
  }
  return s;
}

bool GcodeOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = "gcode options: " + m;
    return false;
  };
  if (!(filament_diameter_mm >= 0.0 && filament_diameter_mm <= 100.0))
    return fail("filament diameter must be in [0, 100] mm (0 = from the file)");
  if (!(default_width_mm >= 0.0 && default_width_mm <= 100.0))
    return fail("default extrusion width must be in [0, 100] mm (0 = the slicer's)");
  if (!(arc_chord_deg >= 0.01 && arc_chord_deg <= 90.0))
    return fail("arc chord angle must be in [0.01, 90] degrees");
  if (!std::isfinite(min_margin_mm)) return fail("minimum margin must be finite");
  if (const char* m = detail::spinLimitsError(max_spin_energy, max_axis_angle_deg,
                                              max_com_offset_mm, spin_axis, spin_point))
    return fail(m);
  return true;
}

Moments segmentMoments(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double m) {
  Moments M;
  M.v = m;
  M.p = m * (a + b) / 2.0;
  M.pp = m * ((a * a.transpose() + b * b.transpose()) / 3.0 +
              (a * b.transpose() + b * a.transpose()) / 6.0);
  return M;
}

GcodeResult analyzeGcodeFile(const std::string& path, const GcodeOptions& options,
                             const RunContext& run) {
  namespace fs = std::filesystem;
  auto bad = [&](const std::string& why) {
    throwError(ErrorCode::kBadInput, "cannot read G-code '" + path + "': " + why);
  };
  std::error_code ec;
  if (!fs::exists(path, ec)) bad("file does not exist");
  if (!fs::is_regular_file(path, ec)) bad("not a regular file");
  std::ifstream f(path, std::ios::binary);
  if (!f) bad("file cannot be opened");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (text.empty()) bad("file is empty");
  if (text.compare(0, 4, "GCDE") == 0)
    bad("binary G-code (.bgcode) is not supported: export plain G-code");
  return analyzeGcode(text, options, path, run);
}

}  // namespace sfcarve
