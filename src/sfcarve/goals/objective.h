// The objective interface: what a goal optimises, as least-squares residuals of the carved
// object's moments with their exact Jacobian (docs/method.md section 6; paper eq. 6-9,
// appendix B). One class per goal implements it (stand.h, spin_objective.h); everything that
// optimises (solve.h, refine.h) and scores (carve.h) goes through this interface only.
//
// Mass model (uniform density): the carved object has moments
//     M(tau) = base - sum_i hollowBox(cell_i, tau_i)
// where `base` = body moments (outer mesh) minus the voids of every cell that is not a variable
// (e.g. dithered cells with per-face offsets), and tau_i in [0, 1/2] is the uniform offset of
// free cell i in LATTICE units (0 = empty cell, 1/2 = solid, no void).
//
// Costs follow the Ceres convention: energy = 0.5 |r|^2.
//
// The Jacobian is written once per goal, from the moments: with w_i = 1 - 2 tau_i, the
// derivative of the carved moments with respect to tau_i is, about the carved centre of mass c,
//     dV/dtau_i = alpha_i,   dc/dtau_i = a_i d_i,   dC/dtau_i = alpha_i d_i d_i^T + beta_i A A^T
// with d_i = c_i - c (cell centre minus centre of mass, mm), C the central second moment,
// A the lattice matrix and (solid model) alpha_i = 6 D w_i^2, a_i = alpha_i / V,
// beta_i = (10/12) D w_i^4, D = |det A| (print_model.h gives them for sparse infill).
// A goal maps (dV, dc, dC) to dr (Objective::columns).
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "sfcarve/core/moments.h"
#include "sfcarve/lattice/cell_grid.h"
#include "sfcarve/lattice/lattice_geometry.h"
#include "sfcarve/lattice/structure.h"
#include "sfcarve/print/print_model.h"

namespace sfcarve {

// One Jacobian column dr/dtau_i: entry k at p[k * stride] (null p = not wanted).
struct JacColumn {
  double* p = nullptr;
  size_t stride = 1;
  explicit operator bool() const { return p != nullptr; }
  double& operator[](int k) const { return p[size_t(k) * stride]; }
};

// The moment derivative of one free cell (see the top of this file); positions about the
// objective's reference point, mm.
struct CellSensitivity {
  double alpha = 0.0;  // dV/dtau, mm^3 per lattice unit
  double a = 0.0;      // dc/dtau = a d, per lattice unit (alpha / V)
  double beta = 0.0;   // dC/dtau = alpha d d^T + beta A A^T, mm^3 per lattice unit
  std::array<double, 3> d = {0.0, 0.0, 0.0};  // cell centre minus centre of mass, mm
};

// A block of free cells whose Jacobian columns are wanted: cells[i] is written to out[i]
// (skipped when out[i] is null).
struct CellBlock {
  size_t count = 0;
  const CellSensitivity* cells = nullptr;
  const JacColumn* out = nullptr;
  const Eigen::Matrix3d* aat = nullptr;  // A A^T, mm^2
};

// A goal resolved on a model: its targets are in the model frame (world mm). Immutable, so
// one object is shared by every stage of a carve.
class Objective {
 public:
  virtual ~Objective() = default;

  // The goal's name as the CLI spells it ("stand", "spin", "yoyo").
  virtual std::string name() const = 0;
  // Number of residuals (2 stand, 7 spin / yoyo).
  virtual int numResiduals() const = 0;
  // The residuals read the second moments (M.pp); false: M.v and M.p only, so the fast paths
  // skip the second-moment sums.
  virtual bool usesSecondMoments() const = 0;
  // The point (world mm) the fast paths take their sums about, for precision (the body's
  // centre of mass, or the spin point).
  virtual Eigen::Vector3d referencePoint(const Moments& body) const = 0;
  // Residuals of the object whose moments ABOUT `ref` (world mm) are m: numResiduals() values
  // at r. Returns false when they are undefined (m.v <= 0, a vanishing moment about an axis).
  virtual bool residuals(const Moments& m, const Eigen::Vector3d& ref, double* r) const = 0;
  // The Jacobian columns dr/dtau of a block of cells, at the object with moments m about ref
  // (the same m for which residuals() returned true).
  virtual void columns(const Moments& m, const Eigen::Vector3d& ref,
                       const CellBlock& block) const = 0;
  // The table-2 distance (mm) of the object with WORLD moments m from the goal (stand: the
  // centre of mass from the target in xy; spin: the centre of mass from the spin axis).
  virtual double distanceMm(const Moments& m) const = 0;
  // The goal's point in the model frame (stand: the target at ground height; spin: the spin
  // point), world mm.
  virtual Eigen::Vector3d anchor() const = 0;
  // Every parameter the residuals depend on (for RefineHistory's cache key).
  virtual std::vector<double> key() const = 0;
};

using ObjectivePtr = std::shared_ptr<const Objective>;

// 0.5 |r|^2 of the object with WORLD moments m. Throws Error(kInternal) when the residuals
// are undefined.
double energy(const Moments& m, const Objective& objective);
// The residuals of the object with WORLD moments m (reference implementation). Throws
// Error(kInternal) when they are undefined.
Eigen::VectorXd residualsFromMoments(const Moments& m, const Objective& objective);
// 0.5 |r|^2 of the object with moments m ABOUT ref; infinity when m.v <= 0 or undefined.
double energyAbout(const Moments& m, const Eigen::Vector3d& ref, const Objective& objective);

// Energy of the carved structure s: 0.5 |r|^2 of M = body - voidMoments(s), the sums taken
// about the objective's reference point for precision.
double energy(const Moments& body, const Structure& s, const Objective& objective);
// The same as printed with sparse infill (print_model.h): M = base - removedMoments(s, print),
// base = the uncarved print's moments (print_body.h). For print.solid() this is
// energy(base, s, objective) exactly.
double energy(const Moments& base, const Structure& s, const Objective& objective,
              const PrintModel& print);

// Distance (mm) in xy from `target` (world xy mm) to the centre of mass of `m`.
double comDistance(const Moments& m, const Eigen::Vector2d& target);
// Distance (mm) of the centre of mass of `m` from the line through `point` (world mm) along
// world axis `axis` (0 = x, 1 = y, 2 = z).
double comAxisDistance(const Moments& m, const Eigen::Vector3d& point, int axis);

// The fast path used by the solver: residuals and exact Jacobians of M(tau) wrt the uniform
// tau of every free cell, for any Objective. Evaluation is O(#cells) and deterministic: the
// sums over the cells are taken per block of kEvalBlock cells (setSumBlock; the blocks
// TBB-parallel when there are several, the Jacobian columns too), and the block sums are added
// in block order, so the result does not depend on the number of threads.
class UniformTauObjective {
 public:
  static constexpr size_t kEvalBlock = 4096;  // cells per summation block

  // base: WORLD moments of body minus fixed voids; free_cells: lattice cells whose uniform tau
  // is variable, in parameter order. `print` (print_model.h): the free cells remove
  // R = V - (1 - f) E instead of V (their volume factors are cellFactors(): the continuous
  // extension up to tau = 1/2); the default (solid) is the model above. Throws
  // Error(kBadOptions) when objective is null.
  UniformTauObjective(ObjectivePtr objective, const LatticeGeometry& geom, const Moments& base,
                      const std::vector<Ijk>& free_cells, const PrintModel& print = PrintModel());

  // Cells per summation block (default kEvalBlock); 0 = a single block: the sums are then
  // taken serially in cell order.
  void setSumBlock(size_t cells) { sum_block_ = cells; }

  int numResiduals() const { return num_residuals_; }
  size_t numCells() const { return centres_.size(); }
  const Objective& objective() const { return *objective_; }

  // Ceres layout with parameter blocks of block_cells (>= 1) cells: block b holds the free
  // cells b * block_cells ... in order (the last block may be shorter, size_b cells), tau[b][j]
  // is the tau of free cell b * block_cells + j. residuals: numResiduals() values. jacobians
  // may be null; if not, each non-null jacobians[b] receives the row-major numResiduals() x
  // size_b block dr_k / dtau (entry (k, j) at jacobians[b][k * size_b + j]). Returns false
  // (nothing meaningful written) when the model is degenerate (volume <= 0, undefined
  // residuals or non-finite values). tau outside [0, 1/2] uses w = max(0, 1-2tau). The sums are
  // the same as those of the contiguous overload (same cell order and blocks): the values do
  // not depend on block_cells.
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

  ObjectivePtr objective_;
  int num_residuals_ = 2;
  bool second_ = false;                            // objective_->usesSecondMoments()
  Eigen::Vector3d ref_ = Eigen::Vector3d::Zero();  // world mm; all internal moments are about it
  Moments base_ref_;                               // base about ref_
  double det_ = 0.0;                               // |det A|, mm^3 per lattice unit^3
  Eigen::Matrix3d aat_ = Eigen::Matrix3d::Zero();  // A A^T, mm^2
  std::vector<std::array<double, 3>> centres_;     // free cell centres about ref_, mm
  PrintModel print_;                               // mass model of the free cells
  size_t sum_block_ = kEvalBlock;                  // cells per summation block, 0 = all
};

}  // namespace sfcarve
