// Spin and yo-yo figures: the spin point, the table-3 figures and the goal check.
//
// A spin goal has a spin AXIS: the line through the spin point (world mm) along world axis
// `axis` (0 = x, 1 = y, 2 = z). Top (`--goal spin`): axis z; yo-yo (`--goal yoyo`): x or y,
// the model still printed with +z up. Figures are those of uniform density, the inertia tensor
// I taken about the centre of mass in world axes (mm^5).
#pragma once
#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/mesh.h"
#include "sfcarve/core/moments.h"

namespace sfcarve {

// Parses "x" | "y" | "z" to 0 | 1 | 2; throws Error(kBadOptions) otherwise.
int parseSpinAxis(const std::string& name);
// "x" | "y" | "z".
const char* spinAxisName(int axis);

// The lowest point of a mesh: the mean of the vertices at the lowest z (world mm).
Eigen::Vector3d lowestPoint(const TriMesh& mesh);

// The default spin point (world mm).
//   axis z (top): a pointed bottom (contact.pointed()) spins on its lowest point (lowestPoint);
//     otherwise on the centre of the contact region (contact.centroid, at contact.ground_z).
//   axis x or y (yo-yo): the centre of the bounding box of `mesh`.
Eigen::Vector3d defaultSpinPoint(const TriMesh& mesh, const ContactRegion& contact, int axis);

// The table-3 figures of a body with moments `m` about the spin axis (point, axis).
struct SpinFigures {
  int axis = 2;                                  // 0 = x, 1 = y, 2 = z
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // spin point, world mm
  // (I_bb^2 + I_cc^2 + 2 I_bc^2) / I_aa^2 with a the spin axis, (b, c) = (a+1, a+2) mod 3.
  double e_spin = 0.0;
  double e_axis = 0.0;          // (I_ab^2 + I_ac^2) / I_aa^2
  double com_offset_mm = 0.0;   // distance of the centre of mass from the spin axis, mm
  // Angle (deg, [0, 90]) between the principal axis of the LARGEST moment and the spin axis.
  double axis_angle_deg = 0.0;
  Eigen::Vector3d principal_moments = Eigen::Vector3d::Zero();  // ascending, mm^5
  Eigen::Vector3d largest_axis = Eigen::Vector3d::UnitZ();      // unit, world
  Eigen::Vector3d com = Eigen::Vector3d::Zero();                // world mm
  double volume_mm3 = 0.0;
};

// Throws Error(kInternal) when m.v <= 0 or I_aa <= 0.
SpinFigures spinFigures(const Moments& m, const Eigen::Vector3d& point, int axis);

// Goal reached: axis_angle_deg <= axis_deg and com_offset_mm <= com_mm.
struct SpinTolerance {
  double axis_deg = 1.0;  // largest principal axis from the spin axis, degrees, (0, 90]
  double com_mm = 0.1;    // centre of mass from the spin axis, mm, > 0
  bool IsValid(std::string* error) const;
};

struct SpinGoalCheck {
  bool reached = false;
  // Empty when reached; else which figure(s) missed, by how much, e.g.
  // "largest principal axis 3.20 deg from z (tolerance 1 deg, missed by 2.20 deg)".
  std::string message;
};
SpinGoalCheck checkSpinGoal(const SpinFigures& f, const SpinTolerance& tol);

// {"e_spin", "e_axis", "com_offset_mm", "axis_angle_deg", "principal_moments_mm5",
//  "largest_principal_axis", "com_mm"} (deterministic key order). com_mm is shifted by
// `origin_mm` (model frame -> input frame, prepare.h).
nlohmann::ordered_json spinFiguresJson(const SpinFigures& f,
                                       const Eigen::Vector3d& origin_mm = Eigen::Vector3d::Zero());

}  // namespace sfcarve
