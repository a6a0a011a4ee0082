#include "sfcarve/goals/stand.h"

#include <cmath>

#include "sfcarve/core/format_text.h"

namespace sfcarve {

Eigen::Vector3d StandObjective::referencePoint(const Moments& body) const {
  return body.v > 0.0 ? body.centreOfMass() : Eigen::Vector3d::Zero();
}

bool StandObjective::residuals(const Moments& m, const Eigen::Vector3d& ref, double* r) const {
  if (!(m.v > 0.0)) return false;
  const Eigen::Vector2d t = target_ - ref.head<2>();
  const Eigen::Vector2d d = m.p.head<2>() / m.v - t;
  r[0] = d.x();
  r[1] = d.y();
  return true;
}

void StandObjective::columns(const Moments&, const Eigen::Vector3d&,
                             const CellBlock& block) const {
  // dr/dtau_i = dc_xy/dtau_i = a_i d_i (objective.h).
  for (size_t i = 0; i < block.count; ++i) {
    const JacColumn& j = block.out[i];
    if (!j) continue;
    const CellSensitivity& s = block.cells[i];
    j[0] = s.a * s.d[0];
    j[1] = s.a * s.d[1];
  }
}

double StandObjective::distanceMm(const Moments& m) const { return comDistance(m, target_); }

bool StandGoal::IsValid(std::string* error) const {
  std::string why;
  if (!(options_.min_margin_mm >= 0) || !std::isfinite(options_.min_margin_mm))
    why = "StandGoal::min_margin_mm must be >= 0 mm";
  else if (options_.target && !options_.target->allFinite())
    why = "StandGoal::target must be two finite numbers X,Y in mm";
  if (error) *error = why;
  return why.empty();
}

ObjectivePtr StandGoal::resolve(const GoalModel& model) const {
  // The options' points are in the input frame, the objective's in the model frame.
  const Eigen::Vector2d target = options_.target
                                     ? Eigen::Vector2d(*options_.target - model.origin_mm.head<2>())
                                     : model.contact.centroid;
  return std::make_shared<StandObjective>(target);
}

GoalCheck StandGoal::check(const Objective&, const GoalOutcome& outcome) const {
  GoalCheck c;
  c.reached = outcome.margin_mm >= options_.min_margin_mm;
  if (!c.reached)
    c.message = formatText(
        "the model cannot be balanced by carving alone: best support margin %.3f mm "
        "(required %.3g mm)",
        outcome.margin_mm, options_.min_margin_mm);
  return c;
}

nlohmann::ordered_json StandGoal::report(const Objective&, const GoalReport& r) const {
  nlohmann::ordered_json j;
  j["min_margin_mm"] = options_.min_margin_mm;
  j["target_given"] = options_.target.has_value();
  j["support_margin_mm"] = r.margin_mm;
  j["goal_reached"] = r.check.reached;
  return j;
}

std::vector<std::string> StandGoal::summary(const Objective&, const GoalReport& r) const {
  return {formatText("support margin %.3f mm (measured %.3f mm)", r.margin_mm,
                     r.measured_margin_mm)};
}

}  // namespace sfcarve
