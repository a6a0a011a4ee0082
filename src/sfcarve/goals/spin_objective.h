// The objective of the spinning goals (spin.h: a top about z; yoyo.h: a yo-yo about x or y)
// and the goal behaviour they share: the check, the polish and the report.
//
// Residuals (7): with spin axis a and (b, c) = (a + 1, a + 2) mod 3, i.e. (x, y) for a top,
// (y, z) for x and (z, x) for y, I = tr(C) Id - C the inertia about the centre of mass and
// s the spin point (world mm):
//     sqrt(w_spin) * (I_bb/I_aa, I_cc/I_aa, sqrt(2) I_bc/I_aa),
//     sqrt(w_com)  * (c_b - s_b, c_c - s_c),
//     sqrt(w_axis) * (I_ab/I_aa, I_ac/I_aa),
// so 2 * energy = w_spin E_spin + w_com E_com + w_axis E_axis (docs/method.md section 6).
// E_spin = (I_bb^2 + I_cc^2 + 2 I_bc^2) / I_aa^2 is the sum of the squared eigenvalues of the
// (b, c) block of I over I_aa^2; when the spin axis is a principal axis it is
// (I_1^2 + I_2^2) / I_a^2 of the paper.
#pragma once
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/goals/goal.h"
#include "sfcarve/goals/objective.h"
#include "sfcarve/goals/spin_figures.h"

namespace sfcarve {

// Weights of E_spin (dimensionless), E_com (per mm^2) and E_axis (dimensionless). The default
// com and axis weights are large against w_spin, so the terms the goal check measures
// dominate E_spin.
struct SpinWeights {
  double w_spin = 1.0;
  double w_com = 100.0;
  double w_axis = 1000.0;
};

class SpinObjective final : public Objective {
 public:
  // name: "spin" or "yoyo"; spin_point: world mm; axis: 0 = x, 1 = y, 2 = z.
  SpinObjective(std::string name, const Eigen::Vector3d& spin_point, int axis,
                const SpinWeights& weights);

  const Eigen::Vector3d& spinPoint() const { return spin_point_; }
  int axis() const { return axis_; }
  const SpinWeights& weights() const { return w_; }

  std::string name() const override { return name_; }
  int numResiduals() const override { return 7; }
  bool usesSecondMoments() const override { return true; }
  Eigen::Vector3d referencePoint(const Moments&) const override { return spin_point_; }
  bool residuals(const Moments& m, const Eigen::Vector3d& ref, double* r) const override;
  void columns(const Moments& m, const Eigen::Vector3d& ref,
               const CellBlock& block) const override;
  double distanceMm(const Moments& m) const override;
  Eigen::Vector3d anchor() const override { return spin_point_; }
  std::vector<double> key() const override;

 private:
  std::string name_;
  Eigen::Vector3d spin_point_;
  int axis_;
  SpinWeights w_;
};

// The shared part of the spin and yoyo goals. The polish (when refine is on): the carve loop
// minimises w_spin E_spin + w_com E_com + w_axis E_axis, so its best printable structure can
// trade a little axis or com error for E_spin. When that structure misses HALF the goal
// tolerances (predicted by the exact model), one more refine runs on it with the goal terms
// alone, normalised to the tolerances: w_spin = 0, w_com = 1 / (tol_mm / 2)^2 and
// w_axis = 1 / (g sin(tol_deg / 2))^2, where g = (I_3 - I_2) / I_3 of the structure (the
// relative gap between the two largest principal moments: a rotation of the principal frame by
// theta gives E_axis ~ (g sin theta)^2). The polished structure is kept when its goal score
// max(axis_deg / tol_deg, com_mm / tol_mm) is lower.
class SpinningGoal : public Goal {
 public:
  struct Options {
    // A point of the spin axis, mm, in the input frame; default: the goal's (spin.h, yoyo.h).
    std::optional<Eigen::Vector3d> spin_point;
    SpinWeights weights;
    SpinTolerance tolerance;  // checked on the written mesh (the print model's prediction
                              // when the print is sparse: the mesh is solid)
  };
  const Options& options() const { return options_; }
  // The spin axis: 0 = x, 1 = y, 2 = z.
  virtual int axis() const = 0;

  bool IsValid(std::string* error) const override;
  ObjectivePtr resolve(const GoalModel& model) const override;
  GoalCheck check(const Objective& objective, const GoalOutcome& outcome) const override;
  std::optional<PolishPlan> polish(const Objective& objective,
                                   const Moments& best) const override;
  bool keepPolish(const Objective& objective, const Moments& before,
                  const Moments& after) const override;
  std::string reportKey() const override { return "spin"; }
  nlohmann::ordered_json report(const Objective& objective, const GoalReport& r) const override;
  std::vector<std::string> summary(const Objective& objective,
                                   const GoalReport& r) const override;

 protected:
  explicit SpinningGoal(const Options& options) : options_(options) {}
  // The default spin point (model frame, mm) on a model.
  virtual Eigen::Vector3d defaultPoint(const GoalModel& model) const = 0;
  // What IsValid adds for this goal ("" when fine).
  virtual std::string axisError() const { return ""; }

 private:
  SpinFigures figures(const Objective& objective, const Moments& m) const;
  Options options_;
};

}  // namespace sfcarve
