#include "sfcarve/lattice/lattice_geometry.h"

#include <cmath>

namespace sfcarve {

LatticeGeometry LatticeGeometry::make(double edge_mm, double alpha_deg,
                                      const Eigen::Vector3d& origin) {
  LatticeGeometry g;
  g.alpha_deg = alpha_deg;
  g.edge_mm = edge_mm;
  const double alpha = alpha_deg * M_PI / 180.0;
  g.s = 1.0 / (std::sqrt(2.0) * std::tan(alpha));
  g.h = edge_mm / std::sqrt(2.0 / 3.0 + g.s * g.s / 3.0);
  const double r3 = std::sqrt(3.0), r2 = std::sqrt(2.0), r6 = std::sqrt(6.0);
  const Eigen::Vector3d d1(std::sqrt(2.0 / 3.0), 0.0, 1.0 / r3);
  const Eigen::Vector3d d2(-1.0 / r6, 1.0 / r2, 1.0 / r3);
  const Eigen::Vector3d d3(-1.0 / r6, -1.0 / r2, 1.0 / r3);
  const Eigen::Vector3d d[3] = {d1, d2, d3};
  for (int k = 0; k < 3; ++k) {
    g.A.col(k) = g.h * Eigen::Vector3d(d[k].x(), d[k].y(), g.s * d[k].z());
  }
  g.Ainv = g.A.inverse();
  g.origin = origin;
  return g;
}

double LatticeGeometry::faceDistance(int axis) const {
  const int b = (axis + 1) % 3, c = (axis + 2) % 3;
  return std::abs(det()) / A.col(b).cross(A.col(c)).norm();
}

}  // namespace sfcarve
