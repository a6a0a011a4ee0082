// Floating a closed body (docs/method.md, "The float goal"): the part of its enclosed volume
// below a water plane, the waterplane section, the waterline at which a given volume is
// displaced, and the righting arm when heeled. Only the mesh is used: `verify --float` and the
// float goal's check read the written mesh through it, independently of the carve's cell
// integrals.
//
// Densities are in g/cm^3, volumes in mm^3, masses in g (1 g/cm^3 * 1 mm^3 = 1e-3 g).
#pragma once
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/moments.h"

namespace sfcarve {

// The plane n . p = d (n a unit vector, world mm) cutting a closed, outward-oriented mesh.
struct PlaneCut {
  Moments below;   // moments of the enclosed region with n . p < d, world mm
  double area_mm2 = 0.0;  // area of the section (the region's cap on the plane)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // of the section, world mm
  // Central second moments of the section in the plane basis (e1, e2), mm^4:
  // [int u^2, int u v; int u v, int v^2] with (u, v) the coordinates along e1, e2 from the
  // centroid.
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = Eigen::Vector3d::UnitY();  // e1 x e2 = n
  // The least second moment of the section about an axis in the plane through its centroid
  // (mm^4), and that axis (unit, world).
  double least_second_mm4 = 0.0;
  Eigen::Vector3d least_axis = Eigen::Vector3d::UnitX();
};

// Cuts `mesh` (closed, consistently oriented outward) by the plane n . p = d. Exact up to
// rounding: each triangle is clipped to the half-space and its tetrahedron to a point of the
// plane is summed; the section's integrals come from the cut edges (Green's theorem).
PlaneCut cutBelow(const TriMesh& mesh, const Eigen::Vector3d& n, double d);

// The plane offset d along n at which the volume below is `volume_mm3`, found by bisection
// with Newton steps (dV/dd is the section area). `submerged` when the mesh encloses no more
// than that volume (d is then the top of the mesh along n).
struct Waterline {
  double d = 0.0;
  PlaneCut cut;
  bool submerged = false;
};
Waterline floatAt(const TriMesh& mesh, const Eigen::Vector3d& n, double volume_mm3);

struct FloatOptions {
  double density_g_cm3 = 1.24;        // the print's material (PLA)
  double fluid_density_g_cm3 = 1.0;   // fresh water
  double heel_step_deg = 5.0;         // GZ curve from 0 to 90 degrees in these steps
  bool IsValid(std::string* error) const;
};

// The float figures of a body: `outer` is the envelope that displaces the fluid (its voids are
// sealed air), `material` the moments of the material (the printed volume), world mm.
struct FloatFigures {
  bool floats = false;           // the displaced volume is less than the envelope's volume
  double mass_g = 0.0;
  double displaced_mm3 = 0.0;    // mass / fluid density
  double envelope_mm3 = 0.0;     // volume enclosed by `outer`
  double reserve = 0.0;          // 1 - displaced / envelope: the fraction above the water
  double waterline_z_mm = 0.0;   // upright: the water plane's height
  double draft_mm = 0.0;         // waterline above the lowest point
  Eigen::Vector3d com = Eigen::Vector3d::Zero();       // centre of mass G
  Eigen::Vector3d buoyancy = Eigen::Vector3d::Zero();  // centre of buoyancy B (upright)
  double heel_offset_mm = 0.0;   // |G_xy - B_xy|: 0 in equilibrium without heel or trim
  double waterplane_area_mm2 = 0.0;
  double waterplane_least_mm4 = 0.0;  // I_wl, about the weakest axis
  Eigen::Vector3d weakest_axis = Eigen::Vector3d::UnitX();  // horizontal, unit
  double bg_mm = 0.0;            // height of G over B
  double gm_mm = 0.0;            // I_wl / V_sub - BG (the least over every horizontal axis)
  // Righting arm (mm) at heel angles 0, step, ..., 90 degrees about the weakest axis, each
  // way (+ and - rotation about weakest_axis); positive rights the body.
  std::vector<double> heel_deg, gz_plus_mm, gz_minus_mm;
  // The first heel angle (deg, > 0) at which the righting arm of either side vanishes
  // (linear interpolation between steps); none when it stays positive up to 90 degrees.
  std::optional<double> vanishing_deg;
};

// Throws Error(kBadInput) when outer encloses no volume or material.v <= 0.
FloatFigures floatFigures(const TriMesh& outer, const Moments& material,
                          const FloatOptions& options);

// What keeps figures f from floating upright: it sinks or keeps less than min_reserve of its
// envelope above the water; |G_xy - B_xy| > tol_mm; GM < min_gm_mm; a righting arm that is
// not positive on either side at a tabulated heel in (0, up_to_deg]. One line per missed
// figure, empty when it floats upright.
std::vector<std::string> floatFailures(const FloatFigures& f, double tol_mm, double min_gm_mm,
                                       double up_to_deg = 45.0, double min_reserve = 0.0);

// The figures as JSON (deterministic key order; positions shifted by origin_mm, model frame
// -> input frame).
nlohmann::ordered_json floatFiguresJson(const FloatFigures& f,
                                        const Eigen::Vector3d& origin_mm = Eigen::Vector3d::Zero());

// The outer envelope of a printable mesh (outer surface + inward void shells): its shells of
// positive enclosed volume.
TriMesh outerEnvelope(const TriMesh& mesh);

}  // namespace sfcarve
