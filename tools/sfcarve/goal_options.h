// The goals the CLI offers (`carve --goal NAME`) and their flags: one table entry per goal
// (goal_options.cc), built from the goal's own options struct (goals/*.h).
#pragma once
#include <boost/program_options.hpp>
#include <memory>
#include <string>

#include "sfcarve/goals/goal.h"

namespace sfcarve::cli {

// The goal flags of `carve`: --goal NAME and every goal's own flags (goal_options.cc holds
// one table entry per goal: its name, its flags and how they make it).
class GoalFlags {
 public:
  GoalFlags();
  ~GoalFlags();
  GoalFlags(const GoalFlags&) = delete;
  GoalFlags& operator=(const GoalFlags&) = delete;

  // The flags, writing into this object when parsed.
  boost::program_options::options_description options();
  // The goal --goal names (after parsing).
  const std::string& name() const;
  // The goal named by --goal with its flags. Throws Error(kBadOptions) for an unknown name, a
  // flag that does not parse, or a flag of another goal given explicitly (vm: the parsed
  // flags).
  GoalPtr make(const boost::program_options::variables_map& vm) const;

  struct Values;  // every goal's flag values (goal_options.cc)

 private:
  std::unique_ptr<Values> v_;
};

}  // namespace sfcarve::cli
