#include "goal_options.h"

#include <algorithm>
#include <functional>
#include <sstream>
#include <vector>

#include "cli_common.h"
#include "sfcarve/core/error.h"
#include "sfcarve/goals/float.h"
#include "sfcarve/goals/spin.h"
#include "sfcarve/goals/spin_objective.h"
#include "sfcarve/goals/stand.h"
#include "sfcarve/goals/yoyo.h"

namespace sfcarve::cli {

namespace po = boost::program_options;

namespace {

Eigen::Vector2d parseXY(const std::string& s) {
  std::istringstream in(s);
  double x, y;
  char comma;
  if (!(in >> x >> comma >> y) || comma != ',' || !(in >> std::ws).eof())
    throw Error(ErrorCode::kBadOptions, "--target must be X,Y in mm (got '" + s + "')");
  return {x, y};
}

Eigen::Vector3d parseXYZ(const std::string& s) {
  std::istringstream in(s);
  double x, y, z;
  char c1, c2;
  if (!(in >> x >> c1 >> y >> c2 >> z) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof())
    throw Error(ErrorCode::kBadOptions, "--spin-point must be X,Y,Z in mm (got '" + s + "')");
  return {x, y, z};
}

}  // namespace

// Every goal's flag values, as parsed.
struct GoalFlags::Values {
  std::string name = "stand";  // --goal
  std::string target;          // stand: --target X,Y
  std::string axis;            // yoyo: --axis x|y
  std::string spin_point;      // spin / yoyo: --spin-point X,Y,Z
  StandGoal::Options stand;
  SpinningGoal::Options spin;
  FloatGoal::Options floating;
  double min_gm_mm = -1.0;     // float: --min-gm (negative: the goal's default)
};

namespace {

using Values = GoalFlags::Values;

SpinningGoal::Options spinOptions(const Values& f) {
  SpinningGoal::Options o = f.spin;
  if (!f.spin_point.empty()) o.spin_point = parseXYZ(f.spin_point);
  return o;
}

// One entry per goal: its name, what it is (for --help), its flags (those no other goal
// reads), and how its flags make it.
struct GoalEntry {
  const char* name;
  const char* help;
  std::vector<const char*> flags;
  std::function<GoalPtr(const Values&)> make;
};

const std::vector<GoalEntry>& goalTable() {
  static const std::vector<const char*> kSpinFlags = {"spin-point", "w-spin", "w-com", "w-axis",
                                                      "spin-tol-deg", "spin-tol-mm"};
  static const std::vector<GoalEntry> table = {
      {"stand", "stand upright", {"target", "min-margin"},
       [](const Values& f) {
         StandGoal::Options o = f.stand;
         if (!f.target.empty()) o.target = parseXY(f.target);
         return std::make_shared<StandGoal>(o);
       }},
      {"spin", "a top, about z", kSpinFlags,
       [](const Values& f) {
         if (!f.axis.empty() && f.axis != "z")
           throw Error(ErrorCode::kBadOptions,
                       "--goal spin spins about z (a horizontal axis is --goal yoyo)");
         return std::make_shared<SpinGoal>(spinOptions(f));
       }},
      {"yoyo", "about --axis x|y", kSpinFlags,
       [](const Values& f) {
         if (f.axis.empty()) throw Error(ErrorCode::kBadOptions, "--goal yoyo needs --axis x or y");
         return std::make_shared<YoyoGoal>(parseSpinAxis(f.axis), spinOptions(f));
       }},
      {"float", "floats upright in a fluid", {"density", "fluid-density", "float-tol-mm", "min-gm", "reserve"},
       [](const Values& f) {
         FloatGoal::Options o = f.floating;
         if (f.min_gm_mm >= 0.0) o.min_gm_mm = f.min_gm_mm;
         return std::make_shared<FloatGoal>(o);
       }},
  };
  return table;
}

}  // namespace

static std::string goalNames() {
  std::string s;
  for (const GoalEntry& e : goalTable())
    s += (s.empty() ? "" : " | ") + std::string(e.name) + " (" + e.help + ")";
  return s;
}

GoalFlags::GoalFlags() : v_(std::make_unique<Values>()) {}
GoalFlags::~GoalFlags() = default;

const std::string& GoalFlags::name() const { return v_->name; }

po::options_description GoalFlags::options() {
  Values* f = v_.get();
  po::options_description d("goal options");
  d.add_options()
      ("goal", po::value(&f->name)->default_value("stand"), goalNames().c_str())
      ("target", po::value(&f->target), "stand target X,Y in mm (default: centre of the contact region)")
      ("min-margin", numberValue(&f->stand.min_margin_mm, f->stand.min_margin_mm), "stand goal: the centre of mass must be at least this far inside the support polygon, mm")
      ("axis", po::value(&f->axis), "yoyo: the horizontal spin axis, x | y (spin: z)")
      ("spin-point", po::value(&f->spin_point), "spin/yoyo: a point X,Y,Z (mm, world) of the spin axis (default spin: the lowest point of a pointed bottom, else the centre of the contact region; yoyo: the centre of the bounding box)")
      ("w-spin", numberValue(&f->spin.weights.w_spin, f->spin.weights.w_spin), "spin/yoyo: weight of E_spin = (I11^2 + I22^2 + 2 I12^2) / I33^2 (axis 3 = spin axis)")
      ("w-com", numberValue(&f->spin.weights.w_com, f->spin.weights.w_com), "spin/yoyo: weight of E_com, the squared distance (mm^2) of the centre of mass from the spin axis, per mm^2")
      ("w-axis", numberValue(&f->spin.weights.w_axis, f->spin.weights.w_axis), "spin/yoyo: weight of E_axis = (I13^2 + I23^2) / I33^2 (the spin axis is a principal axis)")
      ("spin-tol-deg", numberValue(&f->spin.tolerance.axis_deg, f->spin.tolerance.axis_deg), "spin/yoyo goal: the largest-moment principal axis at most this far from the spin axis, degrees")
      ("spin-tol-mm", numberValue(&f->spin.tolerance.com_mm, f->spin.tolerance.com_mm), "spin/yoyo goal: the centre of mass at most this far from the spin axis, mm")
      ("density", numberValue(&f->floating.density_g_cm3, f->floating.density_g_cm3), "float: the print's material density, g/cm^3 (PLA 1.24)")
      ("fluid-density", numberValue(&f->floating.fluid_density_g_cm3, f->floating.fluid_density_g_cm3), "float: the fluid's density, g/cm^3 (fresh water 1)")
      ("float-tol-mm", numberValue(&f->floating.tol_mm, f->floating.tol_mm), "float: the centre of mass at most this far beside the centre of buoyancy (heel and trim free), mm")
      ("reserve", numberValue(&f->floating.reserve, f->floating.reserve), "float: the least fraction of the envelope's volume above the water (freeboard)")
      ("min-gm", po::value(&f->min_gm_mm)->default_value(-1.0, "2 % of the height"), "float: the least metacentric height about every horizontal axis, mm");
  return d;
}

GoalPtr GoalFlags::make(const po::variables_map& vm) const {
  const Values& f = *v_;
  const GoalEntry* entry = nullptr;
  for (const GoalEntry& e : goalTable())
    if (f.name == e.name) entry = &e;
  if (!entry)
    throw Error(ErrorCode::kBadOptions, "--goal must be one of " + goalNames() + " (got '" + f.name + "')");
  // A flag only other goals read is a mistake worth saying (it would be ignored).
  for (const GoalEntry& e : goalTable())
    for (const char* flag : e.flags) {
      const bool mine =
          std::find(entry->flags.begin(), entry->flags.end(), std::string(flag)) !=
          entry->flags.end();
      if (!mine && vm.count(flag) && !vm[flag].defaulted())
        throw Error(ErrorCode::kBadOptions, "--" + std::string(flag) + " is an option of --goal " +
                                                e.name + ", not of --goal " + f.name);
    }
  return entry->make(f);
}

}  // namespace sfcarve::cli
