// Printed (G-code) against predicted (carve report or mesh) mass properties.
//
// The slicer moves the object: PrusaSlicer centres it on the bed and drops it onto z = 0, so
// the G-code frame differs from the model's by a translation (no rotation or scale: none is
// applied by default). The translation is found from the footprint alone:
//   xy: the area centroid of the G-code's first-layer footprint (gcode.h) is moved onto the
//       area centroid of the reference support polygon (the carve's contact region, or
//       contactRegion() of the mesh);
//   z:  the bed (G-code z = 0, the bottom of the first layer) is moved onto the reference
//       ground z (the lowest point of the model).
// Both footprints are convex hulls of (nearly) the same region, the slicer's first-layer
// section and the mesh's contact band, so their centroids agree to a small fraction of the
// extrusion width for models with vertical or widening sides at the bottom.
#pragma once
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sfcarve/check/gcode.h"
#include "sfcarve/core/mesh.h"

namespace sfcarve {

// The frame to place a G-code result into: a support polygon (CCW, xy mm) and the ground z.
struct FootprintFrame {
  std::vector<Eigen::Vector2d> hull;
  double ground_z_mm = 0.0;
};

// The footprint a slicer sees for a mesh: the convex hull of its cross-section at
// `slice_height_mm` above its lowest point (PrusaSlicer slices the first layer at half the
// first layer's height, 0.175 mm for its default 0.35 mm), ground z = the lowest point.
// Closer to the printed first layer than contactRegion()'s band when the bottom edge is
// rounded. When the plane cuts nothing (a height of 0 on a flat bottom), the hull of the
// vertices at or below it.
FootprintFrame meshSectionFootprint(const TriMesh& mesh, double slice_height_mm);

// Translation to add to G-code coordinates to get reference coordinates (see above).
Eigen::Vector3d placementTranslation(const GcodeResult& printed, const FootprintFrame& reference);

// The figures of a carve report (the JSON `sfcarve carve` writes) that a print is checked
// against. Keys: contact.{ground_z_mm, area_mm2, support_polygon_mm}, predicted.{com_mm,
// volume_mm3}, support_margin_mm.
struct CarveReportFigures {
  FootprintFrame contact;
  double contact_area_mm2 = 0.0;
  Eigen::Vector3d predicted_com{0, 0, 0};  // mm, the model's frame
  double predicted_volume_mm3 = 0.0;
  double predicted_margin_mm = 0.0;
};
// Throws Error(kBadInput) naming the file and the missing or malformed key.
CarveReportFigures readCarveReport(const std::string& path);
CarveReportFigures carveReportFigures(const nlohmann::json& report, const std::string& source);

struct GcodeComparison {
  Eigen::Vector3d translation{0, 0, 0};    // G-code frame -> model frame, mm
  Eigen::Vector3d printed_com{0, 0, 0};    // in the model frame, mm
  Eigen::Vector3d predicted_com{0, 0, 0};  // mm
  double com_distance_mm = 0.0;            // |printed - predicted|
  double com_xy_distance_mm = 0.0;
  double predicted_margin_mm = 0.0;
  double printed_margin_mm = 0.0;          // printed com against the printed footprint
  double printed_margin_on_contact_mm = 0.0;  // placed printed com against the carve's polygon
  double footprint_area_mm2 = 0.0, contact_area_mm2 = 0.0;
  double predicted_volume_mm3 = 0.0, printed_volume_mm3 = 0.0;
  nlohmann::json toJson() const;
  std::string summary() const;
};

GcodeComparison compareWithCarve(const GcodeResult& printed, const CarveReportFigures& carve);

}  // namespace sfcarve
