// The stand goal: the printed object stands upright, its centre of mass at least
// min_margin_mm inside the support polygon (docs/method.md section 6).
//
// Residuals (2, mm): (c_x - g_x, c_y - g_y), c = centre of mass, g = target (world xy). The
// target defaults to the centroid of the contact region.
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/goals/goal.h"
#include "sfcarve/goals/objective.h"

namespace sfcarve {

class StandObjective final : public Objective {
 public:
  // target: world xy, mm.
  explicit StandObjective(const Eigen::Vector2d& target) : target_(target) {}

  const Eigen::Vector2d& target() const { return target_; }

  std::string name() const override { return "stand"; }
  int numResiduals() const override { return 2; }
  bool usesSecondMoments() const override { return false; }
  Eigen::Vector3d referencePoint(const Moments& body) const override;
  bool residuals(const Moments& m, const Eigen::Vector3d& ref, double* r) const override;
  void columns(const Moments& m, const Eigen::Vector3d& ref,
               const CellBlock& block) const override;
  double distanceMm(const Moments& m) const override;
  Eigen::Vector3d anchor() const override { return {target_.x(), target_.y(), 0.0}; }
  std::vector<double> key() const override { return {0.0, target_.x(), target_.y()}; }

 private:
  Eigen::Vector2d target_;
};

class StandGoal final : public Goal {
 public:
  struct Options {
    // Target xy, mm, in the input frame (prepare.h); default the contact centroid.
    std::optional<Eigen::Vector2d> target;
    // Reached only when the centre of mass is at least this far inside the support polygon,
    // mm (a centre of mass 0.1 mm inside tips over on a real printed base).
    double min_margin_mm = 1.0;
  };
  StandGoal() = default;
  explicit StandGoal(const Options& options) : options_(options) {}
  const Options& options() const { return options_; }

  std::string name() const override { return "stand"; }
  bool IsValid(std::string* error) const override;
  ObjectivePtr resolve(const GoalModel& model) const override;
  GoalCheck check(const Objective& objective, const GoalOutcome& outcome) const override;
  // "stand": {"min_margin_mm", "target_given", "support_margin_mm", "goal_reached"}.
  std::string reportKey() const override { return "stand"; }
  nlohmann::ordered_json report(const Objective& objective, const GoalReport& r) const override;
  std::vector<std::string> summary(const Objective& objective,
                                   const GoalReport& r) const override;

 private:
  Options options_;
};

}  // namespace sfcarve
