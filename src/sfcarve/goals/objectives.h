// Stand and spin objectives as least-squares residuals with exact Jacobians (docs/method.md
// section 6; paper eq. 6-9, appendix B).
//
// Mass model (uniform density): the carved object has moments
//     M(tau) = base - sum_i hollowBox(cell_i, tau_i)
// where `base` = body moments (outer mesh) minus the voids of every cell that is not a variable
// (e.g. dithered cells with per-face offsets), and tau_i in [0, 1/2] is the uniform offset of
// free cell i in LATTICE units (0 = empty cell, 1/2 = solid, no void).
//
// Residuals r (Ceres convention: cost = 0.5 * |r|^2 — every `energy` below is 0.5 |r|^2):
//   stand (2): (c_x - g_x, c_y - g_y), c = centre of mass (world mm), g = target (world xy mm).
//   spin  (7): sqrt(w_spin) * (I11/I33, I22/I33, sqrt(2) I12/I33),
//              sqrt(w_com)  * (c_x - s_x, c_y - s_y)   (s = spin point, world mm),
//              sqrt(w_axis) * (I13/I33, I23/I33)
//              with I = tr(C) Id - C the inertia about the centre of mass, C = pp - p p^T / v.
//   So 2 * energy = w_spin E_spin + w_com E_com + w_axis E_axis exactly as in docs/method.md 6.
//   yoyo (7): the spin residuals with the axes permuted: spin axis a = spin_axis (world x = 0
//              or y = 1), (b, c) = (a + 1, a + 2) mod 3, i.e. (y, z) for x and (z, x) for y
//              (for a = z this is (x, y): exactly the spin residuals above):
//              sqrt(w_spin) * (I_bb/I_aa, I_cc/I_aa, sqrt(2) I_bc/I_aa),
//              sqrt(w_com)  * (c_b - s_b, c_c - s_c),
//              sqrt(w_axis) * (I_ab/I_aa, I_ac/I_aa).
//   E_spin = (I_bb^2 + I_cc^2 + 2 I_bc^2) / I_aa^2 is the sum of the squared eigenvalues of the
//   (b, c) block of I over I_aa^2 (the squared Frobenius norm of a symmetric 2x2 matrix); when
//   the spin axis is a principal axis it is (I_1^2 + I_2^2) / I_a^2 of the paper.
#pragma once
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/core/moments.h"
#include "sfcarve/print/print_model.h"
#include "sfcarve/lattice/structure.h"

namespace sfcarve {

// kSpin: a top spinning about the vertical (world z) axis through the spin point.
// kYoyo: spinning about a horizontal axis (world x or y, ObjectiveSpec::spin_axis) through the
// spin point; the model is still printed with +z up.
enum class Goal { kStand, kSpin, kYoyo };

// True for the goals with a spin axis (kSpin, kYoyo).
inline bool isSpinGoal(Goal goal) { return goal == Goal::kSpin || goal == Goal::kYoyo; }

// Number of residuals of a goal: 2 (stand) or 7 (spin, yoyo).
int numResiduals(Goal goal);

// The spin axis (0 = x, 1 = y, 2 = z) and the two other axes (b, c) = (a + 1, a + 2) mod 3.
struct SpinAxes {
  int a = 2, b = 0, c = 1;
  explicit SpinAxes(int axis) : a(axis), b((axis + 1) % 3), c((axis + 2) % 3) {}
};

// What to optimise. Defaults: stand over the world origin.
struct ObjectiveSpec {
  Goal goal = Goal::kStand;
  Eigen::Vector2d target = Eigen::Vector2d::Zero();  // stand: target xy, world mm
  // Spin / yoyo: a point of the spin axis (world mm); spin: on the z axis through the contact
  // point. Only its two coordinates across the axis enter the residuals; all three are used as
  // the numerical reference point.
  Eigen::Vector3d spin_point = Eigen::Vector3d::Zero();
  // The spin axis: 2 (z) for kSpin (required), 0 (x) or 1 (y) for kYoyo.
  int spin_axis = 2;
  double w_spin = 1.0;  // weight of E_spin (dimensionless)
  double w_com = 1.0;   // weight of E_com (per mm^2)
  double w_axis = 1.0;  // weight of E_axis (dimensionless)

  bool IsValid(std::string* error) const;
};

// Residuals (size numResiduals(spec.goal)) of the object with WORLD moments `m`. Reference
// implementation (no Jacobian); throws Error(kInternal) when m.v <= 0 or (spin) I33 <= 0.
Eigen::VectorXd residualsFromMoments(const Moments& m, const ObjectiveSpec& spec);

// 0.5 * |residualsFromMoments(m, spec)|^2.
double energy(const Moments& m, const ObjectiveSpec& spec);

// Energy of the carved structure s: 0.5 |r|^2 of M = body - voidMoments(s). Computed about a
// reference point near the object (the spin point / the body's centre of mass) for precision.
double energy(const Moments& body, const Structure& s, const ObjectiveSpec& spec);

// Energy of the structure as printed with sparse infill (print_model.h): M = base -
// removedMoments(s, print), base = the uncarved print's moments (print_body.h). For
// print.solid() this is energy(base, s, spec) exactly.
double energy(const Moments& base, const Structure& s, const ObjectiveSpec& spec,
              const PrintModel& print);

// Distance (mm) in xy from `target` (world xy mm) to the centre of mass of `m`.
double comDistance(const Moments& m, const Eigen::Vector2d& target);

// Distance (mm) of the centre of mass of `m` from the line through `point` (world mm) along
// world axis `axis` (0 = x, 1 = y, 2 = z).
double comAxisDistance(const Moments& m, const Eigen::Vector3d& point, int axis);

// The fast path used by the solver: residuals and exact Jacobians of M(tau) wrt the uniform
// tau of every free cell. Evaluation is O(#cells) and deterministic: the sums over the cells
// are taken per block of kEvalBlock cells (setSumBlock; the blocks TBB-parallel when there are
// several, the Jacobian columns too), and the block sums are added in block order, so the
// result does not depend on the number of threads.
class UniformTauObjective {
 public:
  static constexpr size_t kEvalBlock = 4096;  // cells per summation block

  // base: WORLD moments of body minus fixed voids; free_cells: lattice cells whose uniform tau
  // is variable, in parameter order. Throws Error(kBadOptions) when !spec.IsValid().
  // `print` (print_model.h): the free cells remove R = V - (1 - f) E instead of V (their
  // volume factors are cellFactors(): the continuous extension up to tau = 1/2); the default
  // (solid) is the model above, evaluated with the original expressions.
  UniformTauObjective(const ObjectiveSpec& spec, const LatticeGeometry& geom, const Moments& base,
                      const std::vector<Ijk>& free_cells, const PrintModel& print = PrintModel());

  // Cells per summation block (default kEvalBlock); 0 = a single block: the sums are then
  // taken serially in cell order.
  void setSumBlock(size_t cells) { sum_block_ = cells; }

  int numResiduals() const { return num_residuals_; }
  size_t numCells() const { return centres_.size(); }
  const ObjectiveSpec& spec() const { return spec_; }

  // Ceres layout with parameter blocks of block_cells (>= 1) cells: block b holds the free
  // cells b * block_cells ... in order (the last block may be shorter, size_b cells), tau[b][j]
  // is the tau of free cell b * block_cells + j. residuals: numResiduals() values. jacobians
  // may be null; if not, each non-null jacobians[b] receives the row-major numResiduals() x
  // size_b block dr_k / dtau (entry (k, j) at jacobians[b][k * size_b + j]). Returns false
  // (nothing meaningful written) when the model is degenerate (volume <= 0, I33 <= 0 or
  // non-finite values). tau outside [0, 1/2] uses w = max(0, 1-2tau). The sums are the same as
  // those of the contiguous overload (same cell order and blocks): the values do not depend on
  // block_cells.
  bool Evaluate(const double* const* tau, size_t block_cells, double* residuals,
                double** jacobians) const;

  // Contiguous layout: tau has numCells() values; jacobian (may be null) is column major,
  // numResiduals() x numCells() (column i = dr/dtau_i).
  bool Evaluate(const double* tau, double* residuals, double* jacobian) const;

  // WORLD moments of the carved object for the given tau (numCells() values).
  Moments moments(const double* tau) const;

 private:
  template <typename TauAt, typename JacAt>
  bool evaluateImpl(TauAt tau_at, double* residuals, JacAt jac_at) const;

  ObjectiveSpec spec_;
  int num_residuals_ = 2;
  Eigen::Vector3d ref_ = Eigen::Vector3d::Zero();  // world mm; all internal moments are about it
  Moments base_ref_;                               // base about ref_
  double det_ = 0.0;                               // |det A|, mm^3 per lattice unit^3
  Eigen::Matrix3d aat_ = Eigen::Matrix3d::Zero();  // A A^T, mm^2
  std::vector<std::array<double, 3>> centres_;     // free cell centres about ref_, mm
  PrintModel print_;                               // mass model of the free cells
  size_t sum_block_ = kEvalBlock;                  // cells per summation block, 0 = all
};

}  // namespace sfcarve
