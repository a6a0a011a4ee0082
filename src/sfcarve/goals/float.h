// The float goal: the print floats upright in a fluid, in equilibrium without heel or trim and
// stable (docs/method.md, "The float goal"). Its voids are sealed air: the fluid displaced is
// that of the outer envelope, the mass that of the material.
//
// With h the waterline where the displaced fluid's mass equals the print's mass
// (rho_f V_sub(h) = rho m_v, m_v the material's volume), B(h) the centre of buoyancy, I(h) the
// least second moment of the waterplane section about an axis through its centroid and G the
// centre of mass, the residuals (4, mm) are
//     G_x - B_x(h), G_y - B_y(h)                       (heel-free: G and B on one vertical)
//     min(0, GM - 1.5 gm_min),  GM = I(h) / V_sub(h) - (G_z - B_z(h))   (stability)
//     max(0, V_d - (1 - reserve - 0.02) V_env) / (V_env / height)   (floats, with reserve)
// with V_d = rho m_v / rho_f the displaced volume and V_env the envelope's volume. The
// sections of the envelope are tabulated once per model (V, its first moments, the
// waterplane's area, centroid and least second moment at 513 levels); V and its first moments
// are interpolated by cubic Hermite polynomials whose slopes are the exact dV/dh = A and
// dP/dh = A (c_x, c_y, h), so h(m), B(h) and their derivatives dh/dm = 1 / (rho_f A) are in
// closed form from the cell moments (the Jacobian of objective.h). The goal check measures the
// written mesh by exact clipping (geometry/hydrostatics.h), not the table.
#pragma once
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/geometry/hydrostatics.h"
#include "sfcarve/goals/goal.h"
#include "sfcarve/goals/objective.h"

namespace sfcarve {

class FloatObjective final : public Objective {
 public:
  // outer: the envelope (model frame, closed); densities in g/cm^3; gm_min_mm: the least
  // metacentric height the check requires (the objective aims at 1.5 times it); reserve: the
  // least fraction of the envelope above the water (the objective aims at 2 % more).
  FloatObjective(std::shared_ptr<const TriMesh> outer, double density_g_cm3,
                 double fluid_density_g_cm3, double gm_min_mm, double reserve = 0.0);

  const TriMesh& outer() const { return *outer_; }
  double gmMinMm() const { return gm_min_; }
  double reserve() const { return reserve_; }

  // The hydrostatic state of a body of material volume v (mm^3) and centre of mass g (world
  // mm) from the table: waterline h, B, GM, and their derivatives with respect to v.
  struct State {
    bool sunk = false;       // the displaced volume exceeds the envelope's: h at the top
    double displaced = 0.0;  // V_d, mm^3
    double h = 0.0;          // waterline, mm
    double dh_dv = 0.0;      // dh / dv (0 when sunk)
    double v_sub = 0.0, a = 0.0;  // V_sub(h) and dV_sub/dh (the waterplane area), mm^3, mm^2
    Eigen::Vector3d b = Eigen::Vector3d::Zero(), db_dh = Eigen::Vector3d::Zero();
    double i_wl = 0.0, di_dh = 0.0;  // least second moment of the waterplane, mm^4, mm^3
    double gm = 0.0;                 // I / V_sub - (g_z - B_z), mm
  };
  State state(double v, const Eigen::Vector3d& g) const;

  std::string name() const override { return "float"; }
  int numResiduals() const override { return 4; }
  bool usesSecondMoments() const override { return false; }
  Eigen::Vector3d referencePoint(const Moments& body) const override;
  bool residuals(const Moments& m, const Eigen::Vector3d& ref, double* r) const override;
  void columns(const Moments& m, const Eigen::Vector3d& ref,
               const CellBlock& block) const override;
  // The heel-free offset |G_xy - B_xy| at the table's waterline, mm.
  double distanceMm(const Moments& m) const override;
  // The envelope's centroid in xy at its lowest point.
  Eigen::Vector3d anchor() const override { return anchor_; }
  std::vector<double> key() const override;

 private:
  struct Level {
    double h, v, a, i;
    Eigen::Vector3d p;   // first moments of the submerged part, mm^4
    Eigen::Vector2d c;   // waterplane centroid, xy mm
  };
  std::shared_ptr<const TriMesh> outer_;
  double ratio_ = 1.24;  // rho / rho_f
  double gm_min_ = 0.0;
  double reserve_ = 0.0;
  double v_env_ = 0.0, a_ref_ = 1.0;
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();
  std::vector<Level> levels_;
};

class FloatGoal final : public Goal {
 public:
  struct Options {
    double density_g_cm3 = 1.24;       // the print's material (PLA), g/cm^3
    double fluid_density_g_cm3 = 1.0;  // fresh water
    double tol_mm = 0.1;               // heel-free: |G_xy - B_xy| at most this, mm
    // The least metacentric height, mm, about every horizontal axis; default 2 % of the
    // model's height.
    std::optional<double> min_gm_mm;
    // At least this fraction of the envelope's volume stays above the water (freeboard).
    double reserve = 0.1;
    double heel_step_deg = 5.0;        // the report's GZ curve
  };
  FloatGoal() = default;
  explicit FloatGoal(const Options& options) : options_(options) {}
  const Options& options() const { return options_; }

  std::string name() const override { return "float"; }
  bool IsValid(std::string* error) const override;
  ObjectivePtr resolve(const GoalModel& model) const override;
  // Reached when, on the written mesh (the predicted print with sparse infill), it floats with
  // the reserve, heel-free within tol_mm, with GM >= min_gm_mm and a positive righting arm on both sides
  // from 0 to 45 degrees of heel.
  GoalCheck check(const Objective& objective, const GoalOutcome& outcome) const override;
  // "float": the options and, for input / idealized / naive / dithered / mesh, the figures of
  // floatFiguresJson.
  std::string reportKey() const override { return "float"; }
  nlohmann::ordered_json report(const Objective& objective, const GoalReport& r) const override;
  std::vector<std::string> summary(const Objective& objective,
                                   const GoalReport& r) const override;

 private:
  FloatFigures figures(const Objective& objective, const Moments& material) const;
  Options options_;
};

// Whether float figures pass (floatFailures, hydrostatics.h, up to 45 degrees of heel); the
// message names the figures that missed (empty if none).
GoalCheck checkFloat(const FloatFigures& f, double tol_mm, double min_gm_mm,
                     double min_reserve = 0.0);

}  // namespace sfcarve
