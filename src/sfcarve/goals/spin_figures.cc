#include "sfcarve/goals/spin_figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"

namespace sfcarve {

namespace {

constexpr double kPi = 3.14159265358979323846;

nlohmann::ordered_json vec(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({v.x(), v.y(), v.z()});
}

}  // namespace

int parseSpinAxis(const std::string& name) {
  if (name == "x") return 0;
  if (name == "y") return 1;
  if (name == "z") return 2;
  throwError(ErrorCode::kBadOptions, "spin axis must be x, y or z (got '" + name + "')");
}

const char* spinAxisName(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

Eigen::Vector3d lowestPoint(const TriMesh& mesh) {
  if (mesh.vertices.empty()) throwError(ErrorCode::kBadInput, "spin: the mesh has no vertices");
  double zmin = std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices) zmin = std::min(zmin, v.z());
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& v : mesh.vertices)
    if (v.z() == zmin) {
      sum += v;
      ++n;
    }
  return sum / n;
}

Eigen::Vector3d defaultSpinPoint(const TriMesh& mesh, const ContactRegion& contact, int axis) {
  if (axis == 2) {
    if (contact.pointed()) return lowestPoint(mesh);
    return Eigen::Vector3d(contact.centroid.x(), contact.centroid.y(), contact.ground_z);
  }
  if (mesh.vertices.empty()) throwError(ErrorCode::kBadInput, "spin: the mesh has no vertices");
  Eigen::Vector3d lo = mesh.vertices.front(), hi = lo;
  for (const auto& v : mesh.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return 0.5 * (lo + hi);
}

SpinFigures spinFigures(const Moments& m, const Eigen::Vector3d& point, int axis) {
  if (axis < 0 || axis > 2) throwError(ErrorCode::kInternal, "spin: axis must be 0, 1 or 2");
  if (!(m.v > 0.0)) throwError(ErrorCode::kInternal, "spin: volume is not positive");
  SpinFigures f;
  f.axis = axis;
  f.point = point;
  f.volume_mm3 = m.v;
  f.com = m.centreOfMass();
  // Inertia about the com, computed from moments about the spin point for precision.
  const Moments q = shiftMoments(m, Eigen::Vector3d::Zero(), point);
  const Eigen::Matrix3d c = q.centralSecond();
  const Eigen::Matrix3d inertia = c.trace() * Eigen::Matrix3d::Identity() - c;
  const int a = axis, b = (axis + 1) % 3, cc = (axis + 2) % 3;
  const double iaa = inertia(a, a);
  if (!(iaa > 0.0)) throwError(ErrorCode::kInternal, "spin: the moment about the axis is <= 0");
  f.e_spin = (inertia(b, b) * inertia(b, b) + inertia(cc, cc) * inertia(cc, cc) +
              2.0 * inertia(b, cc) * inertia(b, cc)) /
             (iaa * iaa);
  f.e_axis = (inertia(a, b) * inertia(a, b) + inertia(a, cc) * inertia(a, cc)) / (iaa * iaa);
  Eigen::Vector3d d = f.com - point;
  d[a] = 0.0;
  f.com_offset_mm = d.norm();
  const Principal pr = principal(inertia);
  f.principal_moments = pr.moments;
  f.largest_axis = pr.axes.col(2).normalized();
  if (f.largest_axis[a] < 0.0) f.largest_axis = -f.largest_axis;
  Eigen::Vector3d across = f.largest_axis;
  across[a] = 0.0;
  f.axis_angle_deg = std::atan2(across.norm(), std::abs(f.largest_axis[a])) * 180.0 / kPi;
  return f;
}

bool SpinTolerance::IsValid(std::string* error) const {
  std::string why;
  if (!(axis_deg > 0.0 && axis_deg <= 90.0)) why += "SpinTolerance::axis_deg must be in (0, 90] degrees; ";
  if (!(com_mm > 0.0) || !std::isfinite(com_mm)) why += "SpinTolerance::com_mm must be > 0 mm; ";
  if (error) *error = why;
  return why.empty();
}

SpinGoalCheck checkSpinGoal(const SpinFigures& f, const SpinTolerance& tol) {
  SpinGoalCheck c;
  std::string msg;
  char buf[256];
  if (!(f.axis_angle_deg <= tol.axis_deg)) {
    std::snprintf(buf, sizeof buf,
                  "largest principal axis %.3f deg from %s (tolerance %g deg, missed by %.3f deg)",
                  f.axis_angle_deg, spinAxisName(f.axis), tol.axis_deg,
                  f.axis_angle_deg - tol.axis_deg);
    msg = buf;
  }
  if (!(f.com_offset_mm <= tol.com_mm)) {
    std::snprintf(buf, sizeof buf,
                  "centre of mass %.4f mm from the spin axis (tolerance %g mm, missed by %.4f mm)",
                  f.com_offset_mm, tol.com_mm, f.com_offset_mm - tol.com_mm);
    msg += (msg.empty() ? "" : "; ") + std::string(buf);
  }
  c.reached = msg.empty();
  c.message = msg;
  return c;
}

nlohmann::ordered_json spinFiguresJson(const SpinFigures& f, const Eigen::Vector3d& origin_mm) {
  nlohmann::ordered_json j;
  j["e_spin"] = f.e_spin;
  j["e_axis"] = f.e_axis;
  j["com_offset_mm"] = f.com_offset_mm;
  j["axis_angle_deg"] = f.axis_angle_deg;
  j["principal_moments_mm5"] = vec(f.principal_moments);
  j["largest_principal_axis"] = vec(f.largest_axis);
  j["com_mm"] = vec(toInputFrame(f.com, origin_mm));
  return j;
}

}  // namespace sfcarve
