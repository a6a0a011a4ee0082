#include "sfcarve/goals/spin.h"

namespace sfcarve {

Eigen::Vector3d SpinGoal::defaultPoint(const GoalModel& model) const {
  return defaultSpinPoint(*model.outer, model.contact, 2);
}

}  // namespace sfcarve
