// The yoyo goal: spinning about a horizontal axis (world x or y) through the spin point; the
// model is still printed with +z up (spin_objective.h has the residuals, the check and the
// polish).
#pragma once
#include "sfcarve/goals/spin_objective.h"

namespace sfcarve {

class YoyoGoal final : public SpinningGoal {
 public:
  // axis: 0 = x, 1 = y.
  explicit YoyoGoal(int axis, const Options& options = Options())
      : SpinningGoal(options), axis_(axis) {}
  std::string name() const override { return "yoyo"; }
  int axis() const override { return axis_; }

 protected:
  // The centre of the bounding box of the outer surface (defaultSpinPoint, spin_figures.h).
  Eigen::Vector3d defaultPoint(const GoalModel& model) const override;
  std::string axisError() const override;

 private:
  int axis_;
};

}  // namespace sfcarve
