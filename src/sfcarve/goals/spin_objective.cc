#include "sfcarve/goals/spin_objective.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "sfcarve/core/format_text.h"
#include "sfcarve/lattice/integrals.h"

namespace sfcarve {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The spin axis a and the two other axes (b, c) = (a + 1, a + 2) mod 3.
struct Axes {
  int a, b, c;
  explicit Axes(int axis) : a(axis), b((axis + 1) % 3), c((axis + 2) % 3) {}
};

// Residuals from the central second moment `cm` and the com offset (mm) from the spin point
// across the axis (db, dc). Returns false when I_aa <= 0.
bool spinResiduals(const SpinWeights& w, const Axes& x, const Eigen::Matrix3d& cm, double db,
                   double dc, double* r) {
  const Eigen::Matrix3d inertia = cm.trace() * Eigen::Matrix3d::Identity() - cm;
  const double iaa = inertia(x.a, x.a);
  if (!(iaa > 0.0)) return false;
  const double ss = std::sqrt(w.w_spin), sc = std::sqrt(w.w_com), sa = std::sqrt(w.w_axis);
  r[0] = ss * inertia(x.b, x.b) / iaa;
  r[1] = ss * inertia(x.c, x.c) / iaa;
  r[2] = ss * std::sqrt(2.0) * inertia(x.b, x.c) / iaa;
  r[3] = sc * db;
  r[4] = sc * dc;
  r[5] = sa * inertia(x.b, x.a) / iaa;
  r[6] = sa * inertia(x.c, x.a) / iaa;
  return true;
}

double goalScore(const SpinFigures& f, const SpinTolerance& tol) {
  return std::max(f.axis_angle_deg / tol.axis_deg, f.com_offset_mm / tol.com_mm);
}

nlohmann::ordered_json vec(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({v.x(), v.y(), v.z()});
}

}  // namespace

SpinObjective::SpinObjective(std::string name, const Eigen::Vector3d& spin_point, int axis,
                             const SpinWeights& weights)
    : name_(std::move(name)), spin_point_(spin_point), axis_(axis), w_(weights) {}

bool SpinObjective::residuals(const Moments& m, const Eigen::Vector3d& ref, double* r) const {
  if (!(m.v > 0.0)) return false;
  // The central second moment about the spin point for precision (translation invariant).
  const Axes x(axis_);
  const Eigen::Vector3d sp = spin_point_ - ref;
  const Moments q = shiftMoments(m, Eigen::Vector3d::Zero(), sp);
  const Eigen::Vector3d c = m.centreOfMass();
  return spinResiduals(w_, x, q.centralSecond(), c[x.b] - sp[x.b], c[x.c] - sp[x.c], r);
}

void SpinObjective::columns(const Moments& m, const Eigen::Vector3d& ref,
                            const CellBlock& block) const {
  const Axes x(axis_);
  const int a = x.a, b = x.b, cc = x.c;
  const Eigen::Vector3d sp = spin_point_ - ref;
  const Eigen::Matrix3d cm = shiftMoments(m, Eigen::Vector3d::Zero(), sp).centralSecond();
  const Eigen::Matrix3d inertia = cm.trace() * Eigen::Matrix3d::Identity() - cm;
  const double v = m.v;
  const double iaa = inertia(a, a), inv = 1.0 / iaa;
  const double ss = std::sqrt(w_.w_spin), sc = std::sqrt(w_.w_com), sa = std::sqrt(w_.w_axis),
               r2 = std::sqrt(2.0);
  // Ratios q = I_jk / I_aa and their derivative (dI_jk - q dI_aa) / I_aa.
  const double qbb = inertia(b, b) * inv, qcc = inertia(cc, cc) * inv,
               qbc = inertia(b, cc) * inv, qba = inertia(b, a) * inv,
               qca = inertia(cc, a) * inv;
  const Eigen::Matrix3d& aat = *block.aat;
  const double ktr = aat.trace();
  for (size_t i = 0; i < block.count; ++i) {
    const JacColumn& j = block.out[i];
    if (!j) continue;
    const CellSensitivity& s = block.cells[i];
    const double alpha = s.alpha, beta = s.beta;
    const double* d = s.d.data();
    const double tr = alpha * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + beta * ktr;
    // dI = tr(dC) Id - dC, dC = alpha d d^T + beta A A^T.
    auto dc = [&](int p, int q) { return alpha * d[p] * d[q] + beta * aat(p, q); };
    const double iaa_d = tr - dc(a, a), ibb_d = tr - dc(b, b), icc_d = tr - dc(cc, cc);
    const double ibc_d = -dc(b, cc), iba_d = -dc(b, a), ica_d = -dc(cc, a);
    j[0] = ss * (ibb_d - qbb * iaa_d) * inv;
    j[1] = ss * (icc_d - qcc * iaa_d) * inv;
    j[2] = ss * r2 * (ibc_d - qbc * iaa_d) * inv;
    j[3] = sc * alpha * d[b] / v;
    j[4] = sc * alpha * d[cc] / v;
    j[5] = sa * (iba_d - qba * iaa_d) * inv;
    j[6] = sa * (ica_d - qca * iaa_d) * inv;
  }
}

double SpinObjective::distanceMm(const Moments& m) const {
  return comAxisDistance(m, spin_point_, axis_);
}

std::vector<double> SpinObjective::key() const {
  return {1.0 + axis_,      spin_point_.x(), spin_point_.y(), spin_point_.z(),
          w_.w_spin,        w_.w_com,        w_.w_axis};
}

bool SpinningGoal::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  const std::string axis = axisError();
  if (!axis.empty()) return fail(axis);
  if (options_.spin_point && !options_.spin_point->allFinite())
    return fail("SpinningGoal::spin_point must be three finite numbers X,Y,Z in mm");
  const SpinWeights& w = options_.weights;
  for (double x : {w.w_spin, w.w_com, w.w_axis})
    if (!std::isfinite(x) || x < 0.0)
      return fail(
          "SpinWeights::w_spin, SpinWeights::w_com and SpinWeights::w_axis must be finite and "
          ">= 0");
  if (!(w.w_spin + w.w_com + w.w_axis > 0.0))
    return fail(
        "at least one of SpinWeights::w_spin, SpinWeights::w_com, SpinWeights::w_axis must be "
        "> 0");
  return options_.tolerance.IsValid(error);
}

ObjectivePtr SpinningGoal::resolve(const GoalModel& model) const {
  const Eigen::Vector3d point = options_.spin_point
                                    ? Eigen::Vector3d(*options_.spin_point - model.origin_mm)
                                    : defaultPoint(model);
  return std::make_shared<SpinObjective>(name(), point, axis(), options_.weights);
}

SpinFigures SpinningGoal::figures(const Objective& objective, const Moments& m) const {
  return spinFigures(m, objective.anchor(), axis());
}

GoalCheck SpinningGoal::check(const Objective& objective, const GoalOutcome& outcome) const {
  // The mesh is solid: with sparse infill the print model's prediction is what spins.
  const SpinGoalCheck c = checkSpinGoal(
      figures(objective, outcome.print_solid ? outcome.measured : outcome.predicted),
      options_.tolerance);
  GoalCheck g;
  g.reached = c.reached;
  if (!c.reached) g.message = "the model cannot be made to spin by carving alone: " + c.message;
  return g;
}

std::optional<PolishPlan> SpinningGoal::polish(const Objective& objective,
                                               const Moments& best) const {
  const SpinFigures before = figures(objective, best);
  SpinTolerance half = options_.tolerance;
  half.axis_deg *= 0.5;
  half.com_mm *= 0.5;
  if (checkSpinGoal(before, half).reached) return std::nullopt;
  const Eigen::Vector3d& moments = before.principal_moments;
  const double gap = std::max((moments[2] - moments[1]) / moments[2], 1e-3);
  SpinWeights w;
  w.w_spin = 0.0;
  w.w_com = 1.0 / (half.com_mm * half.com_mm);
  const double axis_unit = gap * std::sin(half.axis_deg * kPi / 180.0);
  w.w_axis = 1.0 / (axis_unit * axis_unit);
  PolishPlan plan;
  plan.objective = std::make_shared<SpinObjective>(name(), objective.anchor(), axis(), w);
  plan.weights = {{"w_com_per_mm2", w.w_com}, {"w_axis", w.w_axis}};
  return plan;
}

bool SpinningGoal::keepPolish(const Objective& objective, const Moments& before,
                              const Moments& after) const {
  return goalScore(figures(objective, after), options_.tolerance) <
         goalScore(figures(objective, before), options_.tolerance);
}

nlohmann::ordered_json SpinningGoal::report(const Objective& objective,
                                            const GoalReport& r) const {
  using J = nlohmann::ordered_json;
  const Eigen::Vector3d& origin = r.origin_mm;
  auto figs = [&](const Moments& m) { return spinFiguresJson(figures(objective, m), origin); };
  J j;
  j["axis"] = spinAxisName(axis());
  j["spin_point_mm"] = vec(toInputFrame(objective.anchor(), origin));
  j["spin_point_given"] = options_.spin_point.has_value();
  j["pointed_bottom"] = r.pointed_bottom;
  const SpinWeights& w = options_.weights;
  j["weights"] = {{"w_spin", w.w_spin}, {"w_com_per_mm2", w.w_com}, {"w_axis", w.w_axis}};
  j["tolerance"] = {{"axis_deg", options_.tolerance.axis_deg},
                    {"com_mm", options_.tolerance.com_mm}};
  j["table3"] = {{"input", figs(r.input)},
                 {"idealized", figs(r.idealized)},
                 {"naive", figs(r.naive)},
                 {"dithered", figs(r.dithered)}};
  j["measured_on_mesh"] = figs(r.measured);
  const GoalPolish& p = r.polish;
  J polish;
  polish["ran"] = p.ran;
  polish["kept"] = p.kept;
  if (p.ran) {
    for (const auto& [k, v] : p.weights.items()) polish[k] = v;
    polish["before"] = figs(p.before);
    polish["after"] = figs(p.after);
    polish["passes"] = p.passes;
    polish["moves_accepted"] = p.moves_accepted;
  }
  j["goal_polish"] = polish;
  j["goal_reached"] = r.check.reached;
  j["goal_message"] = r.check.message;
  return j;
}

std::vector<std::string> SpinningGoal::summary(const Objective& objective,
                                               const GoalReport& r) const {
  const Eigen::Vector3d sp = toInputFrame(objective.anchor(), r.origin_mm);
  std::vector<std::string> lines;
  lines.push_back(formatText("spin axis      %s through (%.3f, %.3f, %.3f) mm", spinAxisName(axis()),
                             sp.x(), sp.y(), sp.z()));
  auto row = [&](const char* name, const Moments& m) {
    const SpinFigures f = figures(objective, m);
    lines.push_back(formatText(
        "  %-12s E_spin %.4f | com %.4f mm from the axis | largest axis %.3f deg | "
        "moments %.5g %.5g %.5g mm^5",
        name, f.e_spin, f.com_offset_mm, f.axis_angle_deg, f.principal_moments[0],
        f.principal_moments[1], f.principal_moments[2]));
  };
  row("input", r.input);
  row("idealized", r.idealized);
  row("naive", r.naive);
  row("dithered", r.dithered);
  row("mesh", r.measured);
  return lines;
}

}  // namespace sfcarve
