#include "sfcarve/goals/float.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "sfcarve/core/error.h"
#include "sfcarve/core/format_text.h"
#include "sfcarve/geometry/body.h"

namespace sfcarve {

namespace {

constexpr int kLevels = 512;          // table intervals over the envelope's height
constexpr double kGmAim = 1.5;        // the objective aims at this multiple of the least GM
constexpr double kReserveAim = 0.02;  // ... and at this much more of the envelope dry
constexpr double kCheckHeelDeg = 45;  // the righting arm must be positive up to here

// Cubic Hermite basis on [0, 1] and its derivative.
struct Hermite {
  double h00, h10, h01, h11, d00, d10, d01, d11;
  explicit Hermite(double t) {
    const double t2 = t * t, t3 = t2 * t;
    h00 = 2 * t3 - 3 * t2 + 1;
    h10 = t3 - 2 * t2 + t;
    h01 = -2 * t3 + 3 * t2;
    h11 = t3 - t2;
    d00 = 6 * t2 - 6 * t;
    d10 = 3 * t2 - 4 * t + 1;
    d01 = -6 * t2 + 6 * t;
    d11 = 3 * t2 - 2 * t;
  }
};

}  // namespace

FloatObjective::FloatObjective(std::shared_ptr<const TriMesh> outer, double density,
                               double fluid, double gm_min_mm, double reserve)
    : outer_(std::move(outer)), ratio_(density / fluid), gm_min_(gm_min_mm), reserve_(reserve) {
  Eigen::Vector3d lo, hi;
  if (!outer_ || !outer_->bounds(&lo, &hi) || !(hi.z() > lo.z()))
    throwError(ErrorCode::kBadInput, "float: the model has no height");
  const double dz = (hi.z() - lo.z()) / kLevels;
  levels_.resize(kLevels + 1);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  // Each level is independent: in parallel, each written by one task.
  tbb::parallel_for(tbb::blocked_range<int>(0, kLevels + 1), [&](const tbb::blocked_range<int>& r) {
    for (int k = r.begin(); k != r.end(); ++k) {
      Level& l = levels_[size_t(k)];
      l.h = k == kLevels ? hi.z() : lo.z() + k * dz;
      // The section just above the bottom for the first level (a flat bottom's area), just
      // below the plane otherwise (cutBelow keeps n . p < d).
      const PlaneCut c = cutBelow(*outer_, z, k == 0 ? l.h + 1e-7 * dz : l.h);
      l.v = k == 0 ? 0.0 : c.below.v;
      l.p = k == 0 ? Eigen::Vector3d::Zero() : c.below.p;
      l.a = c.area_mm2;
      l.c = c.centroid.head<2>();
      l.i = c.least_second_mm4;
    }
  });
  // The envelope's volume: the region below a plane above the top.
  const PlaneCut all = cutBelow(*outer_, z, hi.z() + dz);
  levels_.back().v = all.below.v;
  levels_.back().p = all.below.p;
  v_env_ = all.below.v;
  if (!(v_env_ > 0.0)) throwError(ErrorCode::kBadInput, "float: the envelope encloses no volume");
  a_ref_ = v_env_ / (hi.z() - lo.z());
  const Eigen::Vector3d c = all.below.centreOfMass();
  anchor_ = Eigen::Vector3d(c.x(), c.y(), lo.z());
}

FloatObjective::State FloatObjective::state(double v, const Eigen::Vector3d& g) const {
  State s;
  s.displaced = ratio_ * v;
  const Level& top = levels_.back();
  size_t k = 0;
  double t = 1.0;
  if (!(s.displaced < top.v)) {
    s.sunk = true;
    k = levels_.size() - 2;
  } else {
    // The interval [h_k, h_k+1] holding the displaced volume, then the Hermite cubic's root.
    auto it = std::upper_bound(levels_.begin(), levels_.end(), s.displaced,
                               [](double x, const Level& l) { return x < l.v; });
    k = size_t(std::max<std::ptrdiff_t>(0, (it - levels_.begin()) - 1));
    k = std::min(k, levels_.size() - 2);
  }
  const Level& l0 = levels_[k];
  const Level& l1 = levels_[k + 1];
  const double dz = l1.h - l0.h;
  auto vAt = [&](double x, double* dv) {
    const Hermite b(x);
    *dv = (b.d00 * l0.v + b.d10 * dz * l0.a + b.d01 * l1.v + b.d11 * dz * l1.a) / dz;
    return b.h00 * l0.v + b.h10 * dz * l0.a + b.h01 * l1.v + b.h11 * dz * l1.a;
  };
  if (!s.sunk) {
    const double span = l1.v - l0.v;
    double lo = 0.0, hi = 1.0;
    t = span > 0.0 ? std::clamp((s.displaced - l0.v) / span, 0.0, 1.0) : 0.5;
    for (int it = 0; it < 60; ++it) {
      double dv;
      const double f = vAt(t, &dv) - s.displaced;
      if (f == 0.0) break;
      (f < 0.0 ? lo : hi) = t;
      double next = dv > 0.0 ? t - f / (dv * dz) : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (std::abs(next - t) < 1e-15) {
        t = next;
        break;
      }
      t = next;
    }
  }
  double dv;
  s.v_sub = vAt(t, &dv);
  s.a = dv;
  s.h = l0.h + t * dz;
  const Hermite b(t);
  // dP/dh = A (c_x, c_y, h) at the levels.
  const Eigen::Vector3d m0 = l0.a * Eigen::Vector3d(l0.c.x(), l0.c.y(), l0.h);
  const Eigen::Vector3d m1 = l1.a * Eigen::Vector3d(l1.c.x(), l1.c.y(), l1.h);
  const Eigen::Vector3d p = b.h00 * l0.p + b.h10 * dz * m0 + b.h01 * l1.p + b.h11 * dz * m1;
  const Eigen::Vector3d dp = (b.d00 * l0.p + b.d10 * dz * m0 + b.d01 * l1.p + b.d11 * dz * m1) / dz;
  s.b = s.v_sub > 0.0 ? Eigen::Vector3d(p / s.v_sub) : g;
  s.db_dh = s.v_sub > 0.0 ? Eigen::Vector3d((dp - s.b * s.a) / s.v_sub) : Eigen::Vector3d::Zero();
  s.i_wl = l0.i + t * (l1.i - l0.i);
  s.di_dh = (l1.i - l0.i) / dz;
  s.dh_dv = !s.sunk && s.a > 0.0 ? ratio_ / s.a : 0.0;
  s.gm = (s.v_sub > 0.0 ? s.i_wl / s.v_sub : 0.0) - (g.z() - s.b.z());
  return s;
}

Eigen::Vector3d FloatObjective::referencePoint(const Moments& body) const {
  return body.v > 0.0 ? body.centreOfMass() : Eigen::Vector3d::Zero();
}

bool FloatObjective::residuals(const Moments& m, const Eigen::Vector3d& ref, double* r) const {
  if (!(m.v > 0.0)) return false;
  const Eigen::Vector3d g = ref + m.p / m.v;
  const State s = state(m.v, g);
  r[0] = g.x() - s.b.x();
  r[1] = g.y() - s.b.y();
  r[2] = std::min(0.0, s.gm - kGmAim * gm_min_);
  r[3] = std::max(0.0, s.displaced - (1.0 - reserve_ - kReserveAim) * v_env_) / a_ref_;
  return true;
}

void FloatObjective::columns(const Moments& m, const Eigen::Vector3d& ref,
                             const CellBlock& block) const {
  const Eigen::Vector3d g = ref + m.p / m.v;
  const State s = state(m.v, g);
  const bool gm_active = s.gm - kGmAim * gm_min_ < 0.0;
  const bool sink_active = s.displaced - (1.0 - reserve_ - kReserveAim) * v_env_ > 0.0;
  // d(I / V_sub)/dh + dB_z/dh: the part of dGM/dh that does not come from G.
  const double dgm_dh =
      (s.v_sub > 0.0 ? s.di_dh / s.v_sub - s.i_wl * s.a / (s.v_sub * s.v_sub) : 0.0) +
      s.db_dh.z();
  for (size_t i = 0; i < block.count; ++i) {
    const JacColumn& j = block.out[i];
    if (!j) continue;
    const CellSensitivity& c = block.cells[i];
    const double dh = s.dh_dv * c.alpha;  // dv = alpha, dG = a d
    j[0] = c.a * c.d[0] - s.db_dh.x() * dh;
    j[1] = c.a * c.d[1] - s.db_dh.y() * dh;
    j[2] = gm_active ? dgm_dh * dh - c.a * c.d[2] : 0.0;
    j[3] = sink_active ? ratio_ * c.alpha / a_ref_ : 0.0;
  }
}

double FloatObjective::distanceMm(const Moments& m) const {
  const Eigen::Vector3d g = m.centreOfMass();
  return (g.head<2>() - state(m.v, g).b.head<2>()).norm();
}

std::vector<double> FloatObjective::key() const {
  double sv = 0.0, si = 0.0;
  for (const Level& l : levels_) {
    sv += l.v;
    si += l.i;
  }
  return {2.0, ratio_, gm_min_, reserve_, v_env_, anchor_.x(), anchor_.y(), anchor_.z(), sv, si};
}

bool FloatGoal::IsValid(std::string* error) const {
  std::string why;
  FloatOptions f;
  f.density_g_cm3 = options_.density_g_cm3;
  f.fluid_density_g_cm3 = options_.fluid_density_g_cm3;
  f.heel_step_deg = options_.heel_step_deg;
  if (!f.IsValid(&why)) {
  } else if (!(options_.tol_mm > 0.0) || !std::isfinite(options_.tol_mm)) {
    why = "FloatGoal::tol_mm must be > 0 mm";
  } else if (!(options_.reserve >= 0.0 && options_.reserve < 0.9)) {
    why = "FloatGoal::reserve must be in [0, 0.9)";
  } else if (options_.min_gm_mm && (!(*options_.min_gm_mm >= 0.0) ||
                                    !std::isfinite(*options_.min_gm_mm))) {
    why = "FloatGoal::min_gm_mm must be >= 0 mm";
  }
  if (error) *error = why;
  return why.empty();
}

ObjectivePtr FloatGoal::resolve(const GoalModel& model) const {
  Eigen::Vector3d lo, hi;
  if (!model.outer || !model.outer->bounds(&lo, &hi))
    throwError(ErrorCode::kBadInput, "float: no outer surface");
  const double gm = options_.min_gm_mm ? *options_.min_gm_mm : 0.02 * (hi.z() - lo.z());
  return std::make_shared<FloatObjective>(std::make_shared<TriMesh>(*model.outer),
                                          options_.density_g_cm3, options_.fluid_density_g_cm3,
                                          gm, options_.reserve);
}

FloatFigures FloatGoal::figures(const Objective& objective, const Moments& material) const {
  FloatOptions f;
  f.density_g_cm3 = options_.density_g_cm3;
  f.fluid_density_g_cm3 = options_.fluid_density_g_cm3;
  f.heel_step_deg = options_.heel_step_deg;
  return floatFigures(dynamic_cast<const FloatObjective&>(objective).outer(), material, f);
}

GoalCheck checkFloat(const FloatFigures& f, double tol_mm, double min_gm_mm,
                     double min_reserve) {
  GoalCheck c;
  std::string msg;
  for (const std::string& s : floatFailures(f, tol_mm, min_gm_mm, kCheckHeelDeg, min_reserve))
    msg += (msg.empty() ? "" : "; ") + s;
  c.reached = msg.empty();
  if (!c.reached) c.message = "the model cannot be made to float upright by carving alone: " + msg;
  return c;
}

GoalCheck FloatGoal::check(const Objective& objective, const GoalOutcome& outcome) const {
  const auto& fo = dynamic_cast<const FloatObjective&>(objective);
  return checkFloat(figures(objective, outcome.print_solid ? outcome.measured : outcome.predicted),
                    options_.tol_mm, fo.gmMinMm(), fo.reserve());
}

nlohmann::ordered_json FloatGoal::report(const Objective& objective, const GoalReport& r) const {
  using J = nlohmann::ordered_json;
  const auto& fo = dynamic_cast<const FloatObjective&>(objective);
  J j;
  j["density_g_cm3"] = options_.density_g_cm3;
  j["fluid_density_g_cm3"] = options_.fluid_density_g_cm3;
  j["tol_mm"] = options_.tol_mm;
  j["min_gm_mm"] = fo.gmMinMm();
  j["min_gm_given"] = options_.min_gm_mm.has_value();
  j["reserve"] = options_.reserve;
  const std::pair<const char*, const Moments*> stages[] = {
      {"input", &r.input}, {"idealized", &r.idealized}, {"naive", &r.naive},
      {"dithered", &r.dithered}, {"mesh", &r.measured}};
  J s;
  for (const auto& [name, m] : stages)
    s[name] = m->v > 0.0 ? floatFiguresJson(figures(objective, *m), r.origin_mm) : J(nullptr);
  j["stages"] = s;
  j["goal_reached"] = r.check.reached;
  j["goal_message"] = r.check.message;
  return j;
}

std::vector<std::string> FloatGoal::summary(const Objective& objective,
                                            const GoalReport& r) const {
  const auto& fo = dynamic_cast<const FloatObjective&>(objective);
  const FloatFigures in = figures(objective, r.input), f = figures(objective, r.measured);
  const std::string vanish =
      f.vanishing_deg ? formatText("up to %.0f deg", *f.vanishing_deg) : std::string("to 90 deg");
  return {formatText("float          input %.4g g: %s; mesh %.4g g: %s, waterline %.2f mm "
                     "(draft %.2f mm)",
                     in.mass_g, in.floats ? "floats" : "sinks", f.mass_g,
                     f.floats ? "floats" : "sinks", toInputFrame(f.waterline_z_mm, r.origin_mm.z()),
                     f.draft_mm),
          formatText("               heel-free offset %.3f mm, GM %.3f mm (min %.3g mm), "
                     "righting arm positive %s",
                     f.heel_offset_mm, f.gm_mm, fo.gmMinMm(), vanish.c_str())};
}

}  // namespace sfcarve
