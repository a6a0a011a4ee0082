// Volume moments of the ten integrands {1, x, y, z, x^2, y^2, z^2, xy, yz, zx}.
#pragma once
#include <Eigen/Core>
#include <Eigen/Dense>

namespace sfcarve {

// Integrals over a region, world mm: v = int 1 dV (mm^3), p = int p dV (mm^4),
// pp = int p p^T dV (mm^5). Additive: body minus voids is a subtraction.
struct Moments {
  double v = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Matrix3d pp = Eigen::Matrix3d::Zero();

  Moments& operator+=(const Moments& o) { v += o.v; p += o.p; pp += o.pp; return *this; }
  Moments& operator-=(const Moments& o) { v -= o.v; p -= o.p; pp -= o.pp; return *this; }
  friend Moments operator+(Moments a, const Moments& b) { return a += b; }
  friend Moments operator-(Moments a, const Moments& b) { return a -= b; }

  Eigen::Vector3d centreOfMass() const { return p / v; }
  // Covariance about the centre of mass: int (p-c)(p-c)^T dV, mm^5.
  Eigen::Matrix3d centralSecond() const { return pp - p * p.transpose() / v; }
  // Inertia tensor about the centre of mass for unit density (mm^5):
  // I = tr(C) Id - C with C = centralSecond().
  Eigen::Matrix3d inertia() const {
    const Eigen::Matrix3d c = centralSecond();
    return c.trace() * Eigen::Matrix3d::Identity() - c;
  }
};

}  // namespace sfcarve
