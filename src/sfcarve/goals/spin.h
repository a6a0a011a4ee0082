// The spin goal: a top spinning about the vertical (world z) axis through the spin point
// (spin_objective.h has the residuals, the check and the polish).
#pragma once
#include "sfcarve/goals/spin_objective.h"

namespace sfcarve {

class SpinGoal final : public SpinningGoal {
 public:
  SpinGoal() : SpinningGoal(Options()) {}
  explicit SpinGoal(const Options& options) : SpinningGoal(options) {}
  std::string name() const override { return "spin"; }
  int axis() const override { return 2; }

 protected:
  // A pointed bottom spins on its lowest point; otherwise on the centre of the contact
  // region, at ground height (defaultSpinPoint, spin_figures.h).
  Eigen::Vector3d defaultPoint(const GoalModel& model) const override;
};

}  // namespace sfcarve
