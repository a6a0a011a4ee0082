// The limits of the spin check that verify of a mesh (VerifyOptions, verify.h) and of G-code
// (GcodeOptions, gcode.h) share: validated in one place. Internal to the check module.
#pragma once
#include <Eigen/Core>
#include <cmath>
#include <optional>

namespace sfcarve {
namespace detail {

// The message of the first invalid limit, or nullptr when they are all valid.
inline const char* spinLimitsError(double max_spin_energy, double max_axis_angle_deg,
                                   double max_com_offset_mm, int spin_axis,
                                   const std::optional<Eigen::Vector3d>& spin_point) {
  if (!std::isfinite(max_spin_energy)) return "max spin energy must be finite";
  if (!std::isfinite(max_axis_angle_deg) || max_axis_angle_deg > 90.0)
    return "max axis angle must be <= 90 degrees";
  if (!std::isfinite(max_com_offset_mm)) return "max com offset must be finite";
  if (spin_axis < 0 || spin_axis > 2) return "spin axis must be x, y or z";
  if (spin_point && !spin_point->allFinite()) return "spin point must be finite";
  return nullptr;
}

}  // namespace detail
}  // namespace sfcarve
