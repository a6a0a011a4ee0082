#include "sfcarve/goals/yoyo.h"

namespace sfcarve {

Eigen::Vector3d YoyoGoal::defaultPoint(const GoalModel& model) const {
  return defaultSpinPoint(*model.outer, model.contact, axis_);
}

std::string YoyoGoal::axisError() const {
  if (axis_ == 0 || axis_ == 1) return "";
  return "YoyoGoal::axis must be x (0) or y (1) for the yoyo goal";
}

}  // namespace sfcarve
