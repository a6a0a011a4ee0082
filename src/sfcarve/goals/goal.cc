#include "sfcarve/goals/goal.h"

namespace sfcarve {

std::optional<PolishPlan> Goal::polish(const Objective&, const Moments&) const {
  return std::nullopt;
}

bool Goal::keepPolish(const Objective&, const Moments&, const Moments&) const { return false; }

std::string Goal::reportKey() const { return ""; }

nlohmann::ordered_json Goal::report(const Objective&, const GoalReport&) const {
  return nullptr;
}

}  // namespace sfcarve
