// The residuals and Jacobian of a UniformTauObjective at tau, the Jacobian analytic and by central differences (step h),
// for the objectives' derivative tests.
#pragma once
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <vector>

#include "sfcarve/goals/objective.h"

namespace sfcarve::testing {

struct JacobianPair {
  Eigen::VectorXd residuals;  // at tau
  Eigen::MatrixXd analytic;  // numResiduals x numCells
  Eigen::MatrixXd central;   // the same, by central differences
};

// Fails the current test (ADD_FAILURE) when an evaluation fails.
inline JacobianPair jacobians(const UniformTauObjective& u, const std::vector<double>& tau,
                              double h = 1e-6) {
  const int m = u.numResiduals();
  const size_t n = u.numCells();
  JacobianPair j{Eigen::VectorXd(m), Eigen::MatrixXd(m, n), Eigen::MatrixXd(m, n)};
  Eigen::VectorXd rp(m), rm(m);
  if (!u.Evaluate(tau.data(), j.residuals.data(), j.analytic.data()))
    ADD_FAILURE() << "Evaluate failed";
  for (size_t i = 0; i < n; ++i) {
    std::vector<double> tp = tau, tm = tau;
    tp[i] += h;
    tm[i] -= h;
    if (!u.Evaluate(tp.data(), rp.data(), nullptr) || !u.Evaluate(tm.data(), rm.data(), nullptr))
      ADD_FAILURE() << "Evaluate failed at cell " << i;
    j.central.col(i) = (rp - rm) / (2 * h);
  }
  return j;
}

}  // namespace sfcarve::testing
