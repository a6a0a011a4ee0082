// The spin / yoyo parts of the carve stage: option checks and the report's "spin" object.
#include <algorithm>
#include <cmath>

#include "sfcarve/carve/carve.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {

namespace {

constexpr double kPi = 3.14159265358979323846;

double goalScore(const SpinFigures& f, const SpinTolerance& tol) {
  return std::max(f.axis_angle_deg / tol.axis_deg, f.com_offset_mm / tol.com_mm);
}

}  // namespace

SpinPolish polishSpinGoal(const Moments& body, const ObjectiveSpec& spec,
                          const SpinTolerance& tol, const RefineOptions& refine_options,
                          Structure* s, const RunContext& run) {
  SpinPolish p;
  const PrintModel& pm = refine_options.print;
  p.before = spinFigures(body - removedMoments(*s, pm), spec.spin_point, spec.spin_axis);
  p.after = p.before;
  SpinTolerance half = tol;
  half.axis_deg *= 0.5;
  half.com_mm *= 0.5;
  if (checkSpinGoal(p.before, half).reached) return p;
  p.ran = true;
  const Eigen::Vector3d& moments = p.before.principal_moments;
  const double gap = std::max((moments[2] - moments[1]) / moments[2], 1e-3);
  ObjectiveSpec ps = spec;
  ps.w_spin = 0.0;
  ps.w_com = 1.0 / (half.com_mm * half.com_mm);
  const double axis_unit = gap * std::sin(half.axis_deg * kPi / 180.0);
  ps.w_axis = 1.0 / (axis_unit * axis_unit);
  p.w_com = ps.w_com;
  p.w_axis = ps.w_axis;
  Structure t = *s;
  p.refine = refine(body, ps, &t, refine_options, nullptr, run);
  const SpinFigures after =
      spinFigures(body - removedMoments(t, pm), spec.spin_point, spec.spin_axis);
  if (goalScore(after, tol) < goalScore(p.before, tol)) {
    p.kept = true;
    p.after = after;
    *s = std::move(t);
  }
  return p;
}

bool spinOptionsValid(const CarveOptions& o, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!isSpinGoal(o.goal)) return true;
  if (o.goal == Goal::kSpin && o.spin_axis != 2)
    return fail("CarveOptions::spin_axis must be z (2) for the spin goal (a horizontal axis is the yoyo goal)");
  if (o.goal == Goal::kYoyo && o.spin_axis != 0 && o.spin_axis != 1)
    return fail("CarveOptions::spin_axis must be x (0) or y (1) for the yoyo goal");
  if (o.spin_point && !o.spin_point->allFinite())
    return fail("CarveOptions::spin_point must be three finite numbers X,Y,Z in mm");
  for (double w : {o.w_spin, o.w_com, o.w_axis})
    if (!std::isfinite(w) || w < 0.0) return fail("CarveOptions::w_spin, CarveOptions::w_com and CarveOptions::w_axis must be finite and >= 0");
  if (!(o.w_spin + o.w_com + o.w_axis > 0.0))
    return fail("at least one of CarveOptions::w_spin, CarveOptions::w_com, CarveOptions::w_axis must be > 0");
  return o.spin_tol.IsValid(error);
}

nlohmann::ordered_json spinReportJson(const CarveOptions& o, const CarveResult& r,
                                      const Eigen::Vector3d& origin) {
  using J = nlohmann::ordered_json;
  J j;
  j["axis"] = spinAxisName(o.goal == Goal::kSpin ? 2 : o.spin_axis);
  const Eigen::Vector3d sp = toInputFrame(r.spin_point, origin);
  j["spin_point_mm"] = J::array({sp.x(), sp.y(), sp.z()});
  j["spin_point_given"] = o.spin_point.has_value();
  j["pointed_bottom"] = r.contact.pointed();
  j["weights"] = {{"w_spin", o.w_spin}, {"w_com_per_mm2", o.w_com}, {"w_axis", o.w_axis}};
  j["tolerance"] = {{"axis_deg", o.spin_tol.axis_deg}, {"com_mm", o.spin_tol.com_mm}};
  j["table3"] = {{"input", spinFiguresJson(r.input.spin, origin)},
                 {"idealized", spinFiguresJson(r.idealized.spin, origin)},
                 {"naive", spinFiguresJson(r.naive.spin, origin)},
                 {"dithered", spinFiguresJson(r.dithered.spin, origin)}};
  j["measured_on_mesh"] = spinFiguresJson(r.measured_spin, origin);
  const SpinPolish& p = r.polish;
  J polish;
  polish["ran"] = p.ran;
  polish["kept"] = p.kept;
  if (p.ran) {
    polish["w_com_per_mm2"] = p.w_com;
    polish["w_axis"] = p.w_axis;
    polish["before"] = spinFiguresJson(p.before, origin);
    polish["after"] = spinFiguresJson(p.after, origin);
    polish["passes"] = p.refine.passes;
    polish["moves_accepted"] = p.refine.moves_accepted;
  }
  j["goal_polish"] = polish;
  j["goal_reached"] = r.goal_reached;
  j["goal_message"] = r.goal_message;
  return j;
}

}  // namespace sfcarve
