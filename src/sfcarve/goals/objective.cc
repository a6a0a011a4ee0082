#include "sfcarve/goals/objective.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sfcarve/core/detail/blocks.h"
#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {

Eigen::VectorXd residualsFromMoments(const Moments& m, const Objective& objective) {
  if (!(m.v > 0.0)) throwError(ErrorCode::kInternal, "objective: volume is not positive");
  Eigen::VectorXd r(objective.numResiduals());
  if (!objective.residuals(m, Eigen::Vector3d::Zero(), r.data()))
    throwError(ErrorCode::kInternal, "objective: the residuals are undefined for this body");
  return r;
}

double energy(const Moments& m, const Objective& objective) {
  return 0.5 * residualsFromMoments(m, objective).squaredNorm();
}

double energyAbout(const Moments& m, const Eigen::Vector3d& ref, const Objective& objective) {
  if (!(m.v > 0.0)) return std::numeric_limits<double>::infinity();
  Eigen::VectorXd r(objective.numResiduals());
  if (!objective.residuals(m, ref, r.data())) return std::numeric_limits<double>::infinity();
  return 0.5 * r.squaredNorm();
}

double energy(const Moments& body, const Structure& s, const Objective& objective) {
  const Eigen::Vector3d ref = objective.referencePoint(body);
  const Moments rel = shiftMoments(body, Eigen::Vector3d::Zero(), ref) - voidMoments(s, ref);
  return energy(shiftMoments(rel, ref, Eigen::Vector3d::Zero()), objective);
}

double energy(const Moments& body, const Structure& s, const Objective& objective,
              const PrintModel& print) {
  if (print.solid()) return energy(body, s, objective);
  const Eigen::Vector3d ref = objective.referencePoint(body);
  const Moments rel =
      shiftMoments(body, Eigen::Vector3d::Zero(), ref) - removedMoments(s, print, ref);
  return energy(shiftMoments(rel, ref, Eigen::Vector3d::Zero()), objective);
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

UniformTauObjective::UniformTauObjective(ObjectivePtr objective, const LatticeGeometry& geom,
                                         const Moments& base, const std::vector<Ijk>& free_cells,
                                         const PrintModel& print)
    : objective_(std::move(objective)), print_(print) {
  if (!objective_) throwError(ErrorCode::kBadOptions, "objective: no goal given");
  num_residuals_ = objective_->numResiduals();
  second_ = objective_->usesSecondMoments();
  ref_ = objective_->referencePoint(base);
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
  const bool second = second_;
  // Pass 1: sums of w^3, w^3 c and (second moments) w^3 c c^T and w^5 over the free cells, per
  // block of kEvalBlock cells (TBB-parallel over blocks), the block sums added in block order:
  // the result does not depend on the thread count.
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
      if (second) {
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
  Moments m;  // the carved object about ref_
  m.v = base_ref_.v - det_ * s0;
  if (!(m.v > 0.0) || !std::isfinite(m.v)) return false;
  const double v = m.v;
  m.p = base_ref_.p - det_ * Eigen::Vector3d(s1[0], s1[1], s1[2]);
  const Eigen::Vector3d com = m.p / v;  // about ref_
  if (!com.allFinite()) return false;
  if (second) {
    Eigen::Matrix3d s2m;
    s2m << s2[0], s2[3], s2[5], s2[3], s2[1], s2[4], s2[5], s2[4], s2[2];
    m.pp = base_ref_.pp - det_ * s2m - (det_ * s5 / 12.0) * aat_;
  }
  if (!objective_->residuals(m, ref_, residuals)) return false;
  for (int k = 0; k < num_residuals_; ++k)
    if (!std::isfinite(residuals[k])) return false;

  // Pass 2: the moment derivative of every cell, handed to the objective per block.
  const double k6 = 6.0 * det_ / v;
  forEachBlock(n, sum_block_, [&](size_t begin, size_t end, size_t) {
    std::vector<CellSensitivity> cells(end - begin);
    std::vector<JacColumn> out(end - begin);
    bool any = false;
    for (size_t i = begin; i < end; ++i) {
      const JacColumn j = jac_at(i);
      out[i - begin] = j;
      if (!j) continue;
      any = true;
      CellSensitivity& s = cells[i - begin];
      const double w = std::max(0.0, 1.0 - 2.0 * tau_at(i));
      const double w2 = w * w;
      if (print_.solid()) {
        s.a = k6 * w * w;
        s.alpha = 6.0 * det_ * w2;
        s.beta = (10.0 / 12.0) * det_ * w2 * w2;
      } else {
        const CellFactors cf = cellFactors(tau_at(i), print_);
        s.a = -det_ * cf.dg3 / v;
        s.alpha = -det_ * cf.dg3;
        s.beta = -det_ * cf.dg5 / 12.0;
      }
      s.d = {centres_[i][0] - com.x(), centres_[i][1] - com.y(), centres_[i][2] - com.z()};
    }
    if (!any) return;
    CellBlock block;
    block.count = end - begin;
    block.cells = cells.data();
    block.out = out.data();
    block.aat = &aat_;
    objective_->columns(m, ref_, block);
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
