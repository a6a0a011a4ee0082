// Placement of a G-code result into the model's frame and the printed-vs-predicted figures.
#include "sfcarve/check/gcode_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"

namespace sfcarve {
namespace {

using nlohmann::json;

json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

[[noreturn]] void badReport(const std::string& source, const std::string& what) {
  throwError(ErrorCode::kBadInput, "cannot read carve report '" + source + "': " + what);
}

const json& at(const json& j, const char* key, const std::string& where,
               const std::string& source) {
  if (!j.is_object() || !j.contains(key)) badReport(source, "missing key '" + where + key + "'");
  return j.at(key);
}

double number(const json& j, const char* key, const std::string& where,
              const std::string& source) {
  const json& v = at(j, key, where, source);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    badReport(source, "key '" + where + key + "' is not a finite number");
  return v.get<double>();
}

Eigen::Vector3d vec3(const json& j, const char* key, const std::string& where,
                     const std::string& source) {
  const json& v = at(j, key, where, source);
  if (!v.is_array() || v.size() != 3)
    badReport(source, "key '" + where + key + "' is not [x, y, z]");
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) {
    if (!v[size_t(k)].is_number()) badReport(source, "key '" + where + key + "' is not numeric");
    out[k] = v[size_t(k)].get<double>();
  }
  if (!out.allFinite()) badReport(source, "key '" + where + key + "' is not finite");
  return out;
}

}  // namespace

FootprintFrame meshSectionFootprint(const TriMesh& mesh, double slice_height_mm) {
  FootprintFrame f;
  if (mesh.vertices.empty()) return f;
  double zmin = mesh.vertices[0].z();
  for (const auto& v : mesh.vertices) zmin = std::min(zmin, v.z());
  f.ground_z_mm = zmin;
  const double zs = zmin + slice_height_mm;
  std::vector<Eigen::Vector2d> pts;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& a = mesh.vertices[size_t(t[size_t(k)])];
      const Eigen::Vector3d& b = mesh.vertices[size_t(t[size_t((k + 1) % 3)])];
      if ((a.z() - zs) * (b.z() - zs) > 0.0) continue;  // both on one side
      if (a.z() == b.z()) {
        if (a.z() == zs) pts.push_back(a.head<2>()), pts.push_back(b.head<2>());
        continue;
      }
      const double s = (zs - a.z()) / (b.z() - a.z());
      pts.push_back((a + s * (b - a)).head<2>());
    }
  }
  if (pts.empty())
    for (const auto& v : mesh.vertices)
      if (v.z() <= zs) pts.push_back(v.head<2>());
  f.hull = convexHull(std::move(pts));
  return f;
}

Eigen::Vector3d placementTranslation(const GcodeResult& printed, const FootprintFrame& reference) {
  if (reference.hull.empty())
    throwError(ErrorCode::kBadInput, "placement: the reference support polygon is empty");
  const Eigen::Vector2d c = polygonCentroid(reference.hull);
  const Eigen::Vector2d d = c - printed.footprint_centroid;
  return {d.x(), d.y(), reference.ground_z_mm};
}

CarveReportFigures carveReportFigures(const json& report, const std::string& source) {
  CarveReportFigures f;
  const json& contact = at(report, "contact", "", source);
  f.contact.ground_z_mm = number(contact, "ground_z_mm", "contact.", source);
  f.contact_area_mm2 = number(contact, "area_mm2", "contact.", source);
  const json& poly = at(contact, "support_polygon_mm", "contact.", source);
  if (!poly.is_array() || poly.empty())
    badReport(source, "key 'contact.support_polygon_mm' is not a list of points");
  for (const json& p : poly) {
    if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number())
      badReport(source, "key 'contact.support_polygon_mm' has a point that is not [x, y]");
    const Eigen::Vector2d q(p[0].get<double>(), p[1].get<double>());
    if (!q.allFinite()) badReport(source, "key 'contact.support_polygon_mm' is not finite");
    f.contact.hull.push_back(q);
  }
  const json& pred = at(report, "predicted", "", source);
  f.predicted_com = vec3(pred, "com_mm", "predicted.", source);
  f.predicted_volume_mm3 = number(pred, "volume_mm3", "predicted.", source);
  f.predicted_margin_mm = number(report, "support_margin_mm", "", source);
  return f;
}

CarveReportFigures readCarveReport(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) badReport(path, "file cannot be opened");
  json j;
  try {
    in >> j;
  } catch (const json::exception& e) {
    badReport(path, std::string("not JSON (") + e.what() + ")");
  }
  return carveReportFigures(j, path);
}

GcodeComparison compareWithCarve(const GcodeResult& printed, const CarveReportFigures& carve) {
  GcodeComparison c;
  c.translation = placementTranslation(printed, carve.contact);
  c.printed_com = printed.centre_of_mass + c.translation;
  c.predicted_com = carve.predicted_com;
  c.com_distance_mm = (c.printed_com - c.predicted_com).norm();
  c.com_xy_distance_mm = (c.printed_com - c.predicted_com).head<2>().norm();
  c.predicted_margin_mm = carve.predicted_margin_mm;
  c.printed_margin_mm = signedMargin(printed.footprint, printed.centre_of_mass.head<2>());
  c.printed_margin_on_contact_mm = signedMargin(carve.contact.hull, c.printed_com.head<2>());
  c.footprint_area_mm2 = printed.footprint_area_mm2;
  c.contact_area_mm2 = carve.contact_area_mm2;
  c.predicted_volume_mm3 = carve.predicted_volume_mm3;
  c.printed_volume_mm3 = printed.volume_mm3;
  return c;
}

json GcodeComparison::toJson() const {
  return {{"translation_mm", vec(translation)},
          {"printed_com_mm", vec(printed_com)},
          {"predicted_com_mm", vec(predicted_com)},
          {"com_distance_mm", com_distance_mm},
          {"com_xy_distance_mm", com_xy_distance_mm},
          {"predicted_margin_mm", predicted_margin_mm},
          {"printed_margin_mm", printed_margin_mm},
          {"printed_margin_on_contact_mm", printed_margin_on_contact_mm},
          {"footprint_area_mm2", footprint_area_mm2},
          {"contact_area_mm2", contact_area_mm2},
          {"predicted_volume_mm3", predicted_volume_mm3},
          {"printed_volume_mm3", printed_volume_mm3}};
}

std::string GcodeComparison::summary() const {
  char b[1024];
  std::snprintf(
      b, sizeof b,
      "placement: G-code + (%.3f, %.3f, %.3f) mm (footprint centroid onto the contact "
      "centroid, bed onto the ground)\n"
      "com: predicted (%.4f, %.4f, %.4f), printed (%.4f, %.4f, %.4f) mm: distance %.4f mm "
      "(xy %.4f)\n"
      "margin: predicted %.3f mm, printed %.3f mm (on the carve's polygon %.3f mm)\n"
      "footprint: printed %.4g mm^2, contact %.4g mm^2 (%+.2f%%); volume: predicted %.6g, "
      "printed %.6g mm^3 (%+.2f%%)\n",
      translation.x(), translation.y(), translation.z(), predicted_com.x(), predicted_com.y(),
      predicted_com.z(), printed_com.x(), printed_com.y(), printed_com.z(), com_distance_mm,
      com_xy_distance_mm, predicted_margin_mm, printed_margin_mm, printed_margin_on_contact_mm,
      footprint_area_mm2, contact_area_mm2,
      contact_area_mm2 > 0 ? 100.0 * (footprint_area_mm2 / contact_area_mm2 - 1.0) : 0.0,
      predicted_volume_mm3, printed_volume_mm3,
      predicted_volume_mm3 > 0 ? 100.0 * (printed_volume_mm3 / predicted_volume_mm3 - 1.0)
                               : 0.0);
  return b;
}

}  // namespace sfcarve
