// The sheared rhombohedral lattice (docs/method.md section 2): pure geometry, no grids.
//
// Spaces:
//   world   : millimetres, +z up (build direction).
//   lattice : u = (u1,u2,u3); world p = origin + A u. Cell (i,j,k) is the unit cube
//             [i,i+1]x[j,j+1]x[k,k+1] in lattice space.
#pragma once
#include <Eigen/Core>
#include <Eigen/Dense>

namespace sfcarve {

struct LatticeGeometry {
  double alpha_deg = 30.0;  // wall angle from vertical, degrees, in (0, 60]
  double edge_mm = 1.0;     // l = |a_k|, the user's "cell size", mm
  double h = 0.0;           // scale of the unstretched cube, mm (l = h*sqrt(2/3 + s^2/3))
  double s = 0.0;           // vertical stretch 1/(sqrt(2) tan(alpha))
  Eigen::Matrix3d A = Eigen::Matrix3d::Identity();  // columns a1 a2 a3, mm per lattice unit
  Eigen::Matrix3d Ainv = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world mm of lattice point (0,0,0)

  // Builds the lattice for edge length `edge_mm` and wall angle `alpha_deg`.
  static LatticeGeometry make(double edge_mm, double alpha_deg,
                              const Eigen::Vector3d& origin = Eigen::Vector3d::Zero());

  double det() const { return A.determinant(); }  // volume of one cell, mm^3 (= s h^3)
  // Perpendicular distance between the two faces u_a = 0 and u_a = 1, mm (delta).
  double faceDistance(int axis) const;
  // delta for axis 0 (all three are equal for this lattice).
  double delta() const { return faceDistance(0); }
  // Height of one cell (lowest to highest vertex), mm.
  double cellHeight() const { return (A.col(0) + A.col(1) + A.col(2)).z(); }

  Eigen::Vector3d toWorld(const Eigen::Vector3d& u) const { return origin + A * u; }
  Eigen::Vector3d toLattice(const Eigen::Vector3d& p) const { return Ainv * (p - origin); }
};

}  // namespace sfcarve
