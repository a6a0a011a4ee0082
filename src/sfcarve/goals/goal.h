// A goal as the user states it (stand, spin, yoyo, ...): its options, how it resolves to an
// Objective on a prepared model, when it is reached, and what it adds to the report. One class
// per goal, each in its own file (stand.h, spin.h, yoyo.h); the carve (carve.h) knows only
// this interface. docs/contributing.md lists what a new goal implements.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/goals/objective.h"

namespace sfcarve {

// What a goal is resolved against: the prepared model in its model frame (prepare.h).
struct GoalModel {
  const TriMesh* outer = nullptr;  // the outer surface, model frame, mm
  ContactRegion contact;           // its ground contact
  // The input frame is the model frame + origin_mm: points the user gives are in the input
  // frame.
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();
};

// The goal check of a finished carve.
struct GoalCheck {
  bool reached = false;
  std::string message;  // why the goal was missed, in the user's words (empty when reached)
};

// What the carve measured at its end (model frame, mm).
struct GoalOutcome {
  Moments predicted;         // the exact model of the result (the print model's, if sparse)
  Moments measured;          // moments of the written mesh (a solid body)
  bool print_solid = true;   // the print is solid, so the mesh is what is printed
  double margin_mm = 0.0;    // signed distance of the predicted com to the support polygon
};

// A goal's polish: one more refinement of the best structure with another objective (the spin
// goals: the goal terms alone, normalised to the tolerances; carve.h).
struct PolishPlan {
  ObjectivePtr objective;
  nlohmann::ordered_json weights;  // what the report says of the polish objective
};

// The record of a polish run by the carve.
struct GoalPolish {
  bool ran = false;               // the goal asked for it
  bool kept = false;              // ... and its result was kept
  nlohmann::ordered_json weights;  // PolishPlan::weights
  Moments before, after;          // predicted moments before / after, world mm
  int passes = 0;                 // refine passes
  int64_t moves_accepted = 0;     // refine moves accepted
};

// The figures the carve hands a goal for its report and summary (model frame, mm).
struct GoalReport {
  Moments input, idealized, naive, dithered;  // table 2 stages, predicted
  Moments measured;                           // the written mesh
  double margin_mm = 0.0, measured_margin_mm = 0.0;
  bool pointed_bottom = false;                // the contact region is one point
  GoalCheck check;
  GoalPolish polish;
  Eigen::Vector3d origin_mm = Eigen::Vector3d::Zero();  // model frame -> input frame
};

class Goal {
 public:
  virtual ~Goal() = default;

  // The name the CLI spells (`--goal NAME`) and the report's "goal" value.
  virtual std::string name() const = 0;
  // Checks the goal's options; names the field (StandGoal::min_margin_mm, ...) on failure.
  virtual bool IsValid(std::string* error) const = 0;
  // The objective on a model: defaults filled in, points in the model frame.
  virtual ObjectivePtr resolve(const GoalModel& model) const = 0;
  // Whether the carve reached the goal; `objective` is what resolve() returned.
  virtual GoalCheck check(const Objective& objective, const GoalOutcome& outcome) const = 0;

  // A polish of the best structure (predicted moments `best`), or none (the default).
  virtual std::optional<PolishPlan> polish(const Objective& objective,
                                           const Moments& best) const;
  // Whether the polished structure (moments `after`) is kept instead of `before`.
  virtual bool keepPolish(const Objective& objective, const Moments& before,
                          const Moments& after) const;

  // The key of the goal's own object in the JSON report ("spin"), or "" for none (default).
  virtual std::string reportKey() const;
  // That object (positions in the input frame).
  virtual nlohmann::ordered_json report(const Objective& objective, const GoalReport& r) const;
  // Lines of the carve's text summary (positions in the input frame).
  virtual std::vector<std::string> summary(const Objective& objective,
                                           const GoalReport& r) const = 0;
};

using GoalPtr = std::shared_ptr<const Goal>;

}  // namespace sfcarve
