// The goals the CLI offers (`carve --goal NAME`) and their flags: one table entry per goal
// (goal_options.cc), built from the goal's own options struct (goals/*.h).
#pragma once
#include <boost/program_options.hpp>
#include <string>

#include "sfcarve/goals/goal.h"
#include "sfcarve/goals/spin_objective.h"
#include "sfcarve/goals/stand.h"

namespace sfcarve::cli {

// Every goal's flag values, as parsed.
struct GoalFlags {
  std::string name = "stand";  // --goal
  std::string target;          // stand: --target X,Y
  std::string axis;            // yoyo: --axis x|y
  std::string spin_point;      // spin / yoyo: --spin-point X,Y,Z
  StandGoal::Options stand;
  SpinningGoal::Options spin;
};

// The flags of every goal (--goal and each goal's own), writing into *f.
boost::program_options::options_description goalOptions(GoalFlags* f);

// "stand | spin (a top, about z) | yoyo (about --axis x|y)": the goals and what they are.
std::string goalNamesHelp();

// The goal named f.name with its flags. Throws Error(kBadOptions) for an unknown name, a flag
// that does not parse, or a flag of another goal given explicitly (vm: the parsed flags).
GoalPtr makeGoal(const GoalFlags& f, const boost::program_options::variables_map& vm);

}  // namespace sfcarve::cli
