#include "sfcarve/goals/objectives.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "sfcarve/core/detail/blocks.h"
#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {

namespace {

bool finite(double x) { return std::isfinite(x); }

// One Jacobian column dr/dtau_i: entry k at p[k * stride] (null p = not wanted).
struct JacColumn {
  double* p;
  size_t stride;
  explicit operator bool() const { return p != nullptr; }
  double& operator[](int k) const { return p[size_t(k) * stride]; }
};

// Spin residuals from the central second moment C and the com offset (mm) from the spin
// point across the axis (d_b, d_c). Returns false when I_aa <= 0.
bool spinResiduals(const ObjectiveSpec& spec, const Eigen::Matrix3d& c, double db, double dc,
                   double* r) {
  const SpinAxes x(spec.spin_axis);
  const Eigen::Matrix3d inertia = c.trace() * Eigen::Matrix3d::Identity() - c;
  const double iaa = inertia(x.a, x.a);
  if (!(iaa > 0.0)) return false;
  const double ss = std::sqrt(spec.w_spin), sc = std::sqrt(spec.w_com), sa = std::sqrt(spec.w_axis);
  r[0] = ss * inertia(x.b, x.b) / iaa;
  r[1] = ss * inertia(x.c, x.c) / iaa;
  r[2] = ss * std::sqrt(2.0) * inertia(x.b, x.c) / iaa;
  r[3] = sc * db;
  r[4] = sc * dc;
  r[5] = sa * inertia(x.b, x.a) / iaa;
  r[6] = sa * inertia(x.c, x.a) / iaa;
  return true;
}

Eigen::Vector3d referencePoint(const ObjectiveSpec& spec, const Moments& body) {
  if (isSpinGoal(spec.goal)) return spec.spin_point;
  return body.v > 0.0 ? body.centreOfMass() : Eigen::Vector3d::Zero();
}

}  // namespace

int numResiduals(Goal goal) { return isSpinGoal(goal) ? 7 : 2; }

bool ObjectiveSpec::IsValid(std::string* error) const {
  std::ostringstream why;
  if (goal != Goal::kStand && goal != Goal::kSpin && goal != Goal::kYoyo) why << "unknown goal; ";
  if (goal == Goal::kSpin && spin_axis != 2) why << "spin: the spin axis must be z (2); ";
  if (goal == Goal::kYoyo && spin_axis != 0 && spin_axis != 1)
    why << "yoyo: the spin axis must be x (0) or y (1); ";
  if (!target.allFinite()) why << "target must be finite; ";
  if (!spin_point.allFinite()) why << "spin_point must be finite; ";
  for (double w : {w_spin, w_com, w_axis}) {
    if (!finite(w) || w < 0.0) {
      why << "spin weights must be finite and >= 0; ";
      break;
    }
  }
  if (isSpinGoal(goal) && !(w_spin + w_com + w_axis > 0.0))
    why << "at least one spin weight must be > 0; ";
  const std::string s = why.str();
  if (error) *error = s;
  return s.empty();
}

Eigen::VectorXd residualsFromMoments(const Moments& m, const ObjectiveSpec& spec) {
  if (!(m.v > 0.0)) throwError(ErrorCode::kInternal, "objective: volume is not positive");
  Eigen::VectorXd r(numResiduals(spec.goal));
  const Eigen::Vector3d c = m.centreOfMass();
  if (spec.goal == Goal::kStand) {
    r << c.x() - spec.target.x(), c.y() - spec.target.y();
    return r;
  }
  // Central second moment about the spin point for precision (translation invariant).
  const SpinAxes x(spec.spin_axis);
  const Moments q = shiftMoments(m, Eigen::Vector3d::Zero(), spec.spin_point);
  if (!spinResiduals(spec, q.centralSecond(), c[x.b] - spec.spin_point[x.b],
                     c[x.c] - spec.spin_point[x.c], r.data()))
    throwError(ErrorCode::kInternal, "objective: the moment about the spin axis is not positive");
  return r;
}

double energy(const Moments& m, const ObjectiveSpec& spec) {
  return 0.5 * residualsFromMoments(m, spec).squaredNorm();
}

double energy(const Moments& body, const Structure& s, const ObjectiveSpec& spec) {
  const Eigen::Vector3d ref = referencePoint(spec, body);
  const Moments rel = shiftMoments(body, Eigen::Vector3d::Zero(), ref) - voidMoments(s, ref);
  return energy(shiftMoments(rel, ref, Eigen::Vector3d::Zero()), spec);
}

double energy(const Moments& body, const Structure& s, const ObjectiveSpec& spec,
              const PrintModel& print) {
  if (print.solid()) return energy(body, s, spec);
  const Eigen::Vector3d ref = referencePoint(spec, body);
  const Moments rel =
      shiftMoments(body, Eigen::Vector3d::Zero(), ref) - removedMoments(s, print, ref);
  return energy(shiftMoments(rel, ref, Eigen::Vector3d::Zero()), spec);
}

double comDistance(const Moments& m, const Eigen::Vector2d& target) {
  const Eigen::Vector3d c = m.centreOfMass();
  return (Eigen::Vector2d(c.x(), c.y()) - target).norm();
}

double comAxisDistance(const Moments& m, const Eigen::Vector3d& point, int axis) {
  Eigen::Vector3d d = m.centreOfMass() - point;
  d[axis] = 0.0;
  return d.norm();
}

UniformTauObjective::UniformTauObjective(const ObjectiveSpec& spec, const LatticeGeometry& geom,
                                         const Moments& base, const std::vector<Ijk>& free_cells,
                                         const PrintModel& print)
    : spec_(spec), num_residuals_(sfcarve::numResiduals(spec.goal)), print_(print) {
  std::string why;
  if (!spec.IsValid(&why)) throwError(ErrorCode::kBadOptions, "objective: " + why);
  ref_ = referencePoint(spec, base);
  base_ref_ = shiftMoments(base, Eigen::Vector3d::Zero(), ref_);
  det_ = std::abs(geom.det());
  aat_ = geom.A * geom.A.transpose();
  centres_.resize(free_cells.size());
  for (size_t i = 0; i < free_cells.size(); ++i) {
    const Eigen::Vector3d c = cellCentre(geom, free_cells[i]) - ref_;
    centres_[i] = {c.x(), c.y(), c.z()};
  }
}

template <typename TauAt, typename JacAt>
bool UniformTauObjective::evaluateImpl(TauAt tau_at, double* residuals, JacAt jac_at) const {
  const size_t n = centres_.size();
  const bool spin = isSpinGoal(spec_.goal);
  // Pass 1: sums of w^3, w^3 c, (spin) w^3 c c^T and w^5 over the free cells, per block of
  // kEvalBlock cells (TBB-parallel over blocks), the block sums added in block order: the
  // result does not depend on the thread count.
  struct Sums {
    double s0 = 0.0, s5 = 0.0;
    double s1[3] = {0.0, 0.0, 0.0};
    double s2[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};  // xx yy zz xy yz zx
  };
  std::vector<Sums> part(std::max<size_t>(numBlocks(n, sum_block_), 1));
  auto sumBlock = [&](size_t begin, size_t end, size_t b) {
    Sums& s = part[b];
    for (size_t i = begin; i < end; ++i) {
      const double t = tau_at(i);
      const double w = std::max(0.0, 1.0 - 2.0 * t);
      // Removed-volume factors (print_model.h); the solid model keeps its original expressions.
      const CellFactors cf = print_.solid() ? CellFactors() : cellFactors(t, print_);
      const double w3 = print_.solid() ? w * w * w : cf.g3;
      const auto& c = centres_[i];
      s.s0 += w3;
      s.s1[0] += w3 * c[0];
      s.s1[1] += w3 * c[1];
      s.s1[2] += w3 * c[2];
      if (spin) {
        s.s5 += print_.solid() ? w3 * w * w : cf.g5;
        s.s2[0] += w3 * c[0] * c[0];
        s.s2[1] += w3 * c[1] * c[1];
        s.s2[2] += w3 * c[2] * c[2];
        s.s2[3] += w3 * c[0] * c[1];
        s.s2[4] += w3 * c[1] * c[2];
        s.s2[5] += w3 * c[2] * c[0];
      }
    }
  };
  forEachBlock(n, sum_block_, sumBlock);
  double s0 = 0.0, s5 = 0.0;
  double s1[3] = {0.0, 0.0, 0.0};
  double s2[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  for (const Sums& s : part) {
    s0 += s.s0;
    s5 += s.s5;
    for (int k = 0; k < 3; ++k) s1[k] += s.s1[k];
    for (int k = 0; k < 6; ++k) s2[k] += s.s2[k];
  }
  const double v = base_ref_.v - det_ * s0;
  if (!(v > 0.0) || !finite(v)) return false;
  const Eigen::Vector3d p = base_ref_.p - det_ * Eigen::Vector3d(s1[0], s1[1], s1[2]);
  const Eigen::Vector3d com = p / v;  // about ref_
  if (!com.allFinite()) return false;

  if (!spin) {
    residuals[0] = com.x() + ref_.x() - spec_.target.x();
    residuals[1] = com.y() + ref_.y() - spec_.target.y();
    // dc/dtau_i = 6 D w_i^2 (c_i - c) / V (print model: -D dg3_i (c_i - c) / V).
    const double k = 6.0 * det_ / v;
    forEachBlock(n, sum_block_, [&](size_t begin, size_t end, size_t) {
      for (size_t i = begin; i < end; ++i) {
        const JacColumn j = jac_at(i);
        if (!j) continue;
        const double w = std::max(0.0, 1.0 - 2.0 * tau_at(i));
        const double a =
            print_.solid() ? k * w * w : -det_ * cellFactors(tau_at(i), print_).dg3 / v;
        j[0] = a * (centres_[i][0] - com.x());
        j[1] = a * (centres_[i][1] - com.y());
      }
    });
    return true;
  }

  Eigen::Matrix3d s2m;
  s2m << s2[0], s2[3], s2[5], s2[3], s2[1], s2[4], s2[5], s2[4], s2[2];
  const Eigen::Matrix3d pp = base_ref_.pp - det_ * s2m - (det_ * s5 / 12.0) * aat_;
  const Eigen::Matrix3d cm = pp - p * p.transpose() / v;
  const Eigen::Vector3d sp = spec_.spin_point - ref_;
  const SpinAxes x(spec_.spin_axis);
  const int a = x.a, b = x.b, cc = x.c;
  if (!spinResiduals(spec_, cm, com[b] - sp[b], com[cc] - sp[cc], residuals)) return false;
  for (int k = 0; k < 7; ++k)
    if (!finite(residuals[k])) return false;

  const Eigen::Matrix3d inertia = cm.trace() * Eigen::Matrix3d::Identity() - cm;
  const double iaa = inertia(a, a), inv = 1.0 / iaa;
  const double ss = std::sqrt(spec_.w_spin), sc = std::sqrt(spec_.w_com),
               sa = std::sqrt(spec_.w_axis), r2 = std::sqrt(2.0);
  // Ratios q = I_jk / I_aa and their derivative (dI_jk - q dI_aa) / I_aa.
  const double qbb = inertia(b, b) * inv, qcc = inertia(cc, cc) * inv,
               qbc = inertia(b, cc) * inv, qba = inertia(b, a) * inv,
               qca = inertia(cc, a) * inv;
  const double ktr = aat_.trace();
  forEachBlock(n, sum_block_, [&](size_t begin, size_t end, size_t) {
    for (size_t i = begin; i < end; ++i) {
      const JacColumn j = jac_at(i);
      if (!j) continue;
      const double w = std::max(0.0, 1.0 - 2.0 * tau_at(i));
      const double w2 = w * w;
      // dC/dtau_i = alpha d d^T + beta A A^T, d = c_i - c, alpha = 6 D w^2, beta = (10/12) D w^4
      // (print model: alpha = -D dg3, beta = -D dg5 / 12).
      double alpha = 6.0 * det_ * w2, beta = (10.0 / 12.0) * det_ * w2 * w2;
      if (!print_.solid()) {
        const CellFactors cf = cellFactors(tau_at(i), print_);
        alpha = -det_ * cf.dg3;
        beta = -det_ * cf.dg5 / 12.0;
      }
      const double d[3] = {centres_[i][0] - com.x(), centres_[i][1] - com.y(),
                           centres_[i][2] - com.z()};
      const double tr = alpha * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + beta * ktr;
      // dI = tr(dC) Id - dC.
      auto dc = [&](int p, int q) { return alpha * d[p] * d[q] + beta * aat_(p, q); };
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
  });
  return true;
}

bool UniformTauObjective::Evaluate(const double* const* tau, size_t block_cells,
                                   double* residuals, double** jacobians) const {
  if (block_cells < 1) throwError(ErrorCode::kInternal, "objective: block_cells must be >= 1");
  const size_t n = centres_.size(), bc = block_cells;
  return evaluateImpl(
      [tau, bc](size_t i) { return tau[i / bc][i % bc]; }, residuals,
      [jacobians, bc, n](size_t i) -> JacColumn {
        const size_t b = i / bc;
        if (!jacobians || !jacobians[b]) return JacColumn{nullptr, 0};
        const size_t size_b = std::min(bc, n - b * bc);
        return JacColumn{jacobians[b] + i % bc, size_b};
      });
}

bool UniformTauObjective::Evaluate(const double* tau, double* residuals, double* jacobian) const {
  const int m = num_residuals_;
  return evaluateImpl([tau](size_t i) { return tau[i]; }, residuals,
                      [jacobian, m](size_t i) -> JacColumn {
                        return JacColumn{jacobian ? jacobian + i * size_t(m) : nullptr, 1};
                      });
}

Moments UniformTauObjective::moments(const double* tau) const {
  Moments rel = base_ref_;
  for (size_t i = 0; i < centres_.size(); ++i) {
    const double w = std::max(0.0, 1.0 - 2.0 * tau[i]);
    const CellFactors cf = print_.solid() ? CellFactors() : cellFactors(tau[i], print_);
    const double w3 = print_.solid() ? w * w * w : cf.g3;
    const double w5 = print_.solid() ? w3 * w * w : cf.g5;
    const Eigen::Vector3d c(centres_[i][0], centres_[i][1], centres_[i][2]);
    rel.v -= det_ * w3;
    rel.p -= det_ * w3 * c;
    rel.pp -= det_ * w3 * c * c.transpose() + (det_ * w5 / 12.0) * aat_;
  }
  return shiftMoments(rel, ref_, Eigen::Vector3d::Zero());
}

}  // namespace sfcarve
