#include "sfcarve/geometry/hydrostatics.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "sfcarve/core/error.h"
#include "sfcarve/core/format_text.h"
#include "sfcarve/geometry/topology.h"

namespace sfcarve {

namespace {

constexpr double kPi = 3.14159265358979323846;

// An orthonormal basis (e1, e2) of the plane with normal n, e1 x e2 = n; for n = +z it is
// (x, y).
void planeBasis(const Eigen::Vector3d& n, Eigen::Vector3d* e1, Eigen::Vector3d* e2) {
  const Eigen::Vector3d a =
      std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  *e1 = (a - a.dot(n) * n).normalized();
  *e2 = n.cross(*e1);
}

// Accumulates the tetrahedron (r, a, b, c) (positions relative to r) into m.
void addTetra(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
              Moments* m) {
  const double v = a.dot(b.cross(c)) / 6.0;
  const Eigen::Vector3d s = a + b + c;
  m->v += v;
  m->p += v * s / 4.0;
  m->pp += v / 20.0 *
           (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
}

// Green's theorem terms of one oriented edge (x0, y0) -> (x1, y1) of the section's boundary:
// area, first and second moments of the enclosed region.
struct SectionSums {
  double a = 0.0, x = 0.0, y = 0.0, xx = 0.0, yy = 0.0, xy = 0.0;
  void addEdge(double x0, double y0, double x1, double y1) {
    const double c = x0 * y1 - x1 * y0;
    a += 0.5 * c;
    x += (x0 + x1) * c / 6.0;
    y += (y0 + y1) * c / 6.0;
    xx += (x0 * x0 + x0 * x1 + x1 * x1) * c / 12.0;
    yy += (y0 * y0 + y0 * y1 + y1 * y1) * c / 12.0;
    xy += (x0 * y1 + 2.0 * x0 * y0 + 2.0 * x1 * y1 + x1 * y0) * c / 24.0;
  }
};

nlohmann::ordered_json vec(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({v.x(), v.y(), v.z()});
}

Eigen::Vector3d rotate(const Eigen::Vector3d& v, const Eigen::Vector3d& axis, double rad) {
  return Eigen::AngleAxisd(rad, axis) * v;
}

}  // namespace

bool FloatOptions::IsValid(std::string* error) const {
  std::string why;
  if (!(density_g_cm3 > 0.0) || !std::isfinite(density_g_cm3))
    why = "FloatOptions::density_g_cm3 must be > 0 g/cm^3";
  else if (!(fluid_density_g_cm3 > 0.0) || !std::isfinite(fluid_density_g_cm3))
    why = "FloatOptions::fluid_density_g_cm3 must be > 0 g/cm^3";
  else if (!(heel_step_deg > 0.0 && heel_step_deg <= 45.0))
    why = "float: the heel step of the righting-arm curve must be in (0, 45] degrees";
  if (error) *error = why;
  return why.empty();
}

PlaneCut cutBelow(const TriMesh& mesh, const Eigen::Vector3d& n, double d) {
  PlaneCut out;
  planeBasis(n, &out.e1, &out.e2);
  Eigen::Vector3d lo, hi;
  if (!mesh.bounds(&lo, &hi)) return out;
  // The reference point on the plane, near the mesh: its tetrahedra to the cap are flat, so
  // the clipped triangles alone give the region's moments.
  const Eigen::Vector3d mid = 0.5 * (lo + hi);
  const Eigen::Vector3d r = mid - (n.dot(mid) - d) * n;
  Moments m;
  SectionSums s;
  auto uv = [&](const Eigen::Vector3d& q) {  // plane coordinates of q (relative to r)
    return Eigen::Vector2d(q.dot(out.e1), q.dot(out.e2));
  };
  for (const auto& tri : mesh.triangles) {
    std::array<Eigen::Vector3d, 3> p;
    std::array<double, 3> sd;
    int inside = 0;
    for (int k = 0; k < 3; ++k) {
      p[size_t(k)] = mesh.vertices[size_t(tri[size_t(k)])] - r;
      sd[size_t(k)] = n.dot(p[size_t(k)]);  // signed distance to the plane (r lies on it)
      inside += sd[size_t(k)] < 0.0;
    }
    if (inside == 0) continue;
    if (inside == 3) {
      addTetra(p[0], p[1], p[2], &m);
      continue;
    }
    // Sutherland-Hodgman on the triangle: keep sd < 0; the edge between the two created
    // points lies on the plane.
    std::array<Eigen::Vector3d, 4> q;
    std::array<bool, 4> made{};
    int nq = 0;
    for (int k = 0; k < 3; ++k) {
      const int j = (k + 1) % 3;
      const double a = sd[size_t(k)], b = sd[size_t(j)];
      if (a < 0.0) q[size_t(nq++)] = p[size_t(k)];
      if ((a < 0.0) != (b < 0.0)) {
        const double t = a / (a - b);
        Eigen::Vector3d x = p[size_t(k)] + t * (p[size_t(j)] - p[size_t(k)]);
        x -= n.dot(x) * n;  // exactly on the plane
        made[size_t(nq)] = true;
        q[size_t(nq++)] = x;
      }
    }
    for (int k = 1; k + 1 < nq; ++k) addTetra(q[0], q[size_t(k)], q[size_t(k + 1)], &m);
    for (int k = 0; k < nq; ++k) {
      const int j = (k + 1) % nq;
      if (!made[size_t(k)] || !made[size_t(j)]) continue;
      // The cap's boundary runs the other way round (the cap's outward normal is +n).
      const Eigen::Vector2d a = uv(q[size_t(j)]), b = uv(q[size_t(k)]);
      s.addEdge(a.x(), a.y(), b.x(), b.y());
    }
  }
  out.below.v = m.v;
  out.below.p = m.p + m.v * r;
  out.below.pp = m.pp + r * m.p.transpose() + m.p * r.transpose() + m.v * r * r.transpose();
  out.area_mm2 = s.a;
  if (s.a > 0.0) {
    const double cu = s.x / s.a, cv = s.y / s.a;
    out.centroid = r + cu * out.e1 + cv * out.e2;
    out.second << s.xx - s.a * cu * cu, s.xy - s.a * cu * cv, s.xy - s.a * cu * cv,
        s.yy - s.a * cv * cv;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(out.second);
    out.least_second_mm4 = es.eigenvalues()[0];
    // The moment about an axis is the integral of the squared distance ACROSS it: the least
    // is about the axis perpendicular to the least eigenvector.
    const Eigen::Vector2d ev = es.eigenvectors().col(0);
    out.least_axis = n.cross(ev.x() * out.e1 + ev.y() * out.e2).normalized();
  } else {
    out.centroid = r;
  }
  return out;
}

Waterline floatAt(const TriMesh& mesh, const Eigen::Vector3d& n, double volume) {
  Waterline w;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& v : mesh.vertices) {
    lo = std::min(lo, n.dot(v));
    hi = std::max(hi, n.dot(v));
  }
  if (!(lo < hi)) throwError(ErrorCode::kBadInput, "float: the mesh has no extent");
  const PlaneCut top = cutBelow(mesh, n, hi + 1e-9 * (1.0 + std::abs(hi)));
  if (!(volume < top.below.v)) {
    w.d = hi;
    w.cut = top;
    w.submerged = true;
    return w;
  }
  // V(d) is continuous and non-decreasing, V' = section area: bisection, Newton inside.
  double a = lo, b = hi, d = lo + (hi - lo) * (volume / top.below.v);
  for (int it = 0; it < 200 && b - a > 1e-12 * (1.0 + std::abs(hi) + std::abs(lo)); ++it) {
    const PlaneCut c = cutBelow(mesh, n, d);
    const double f = c.below.v - volume;
    if (f == 0.0) {
      a = b = d;
      break;
    }
    (f < 0.0 ? a : b) = d;
    double next = c.area_mm2 > 0.0 ? d - f / c.area_mm2 : 0.5 * (a + b);
    if (!(next > a && next < b)) next = 0.5 * (a + b);
    d = next;
  }
  w.d = d;
  w.cut = cutBelow(mesh, n, d);
  return w;
}

FloatFigures floatFigures(const TriMesh& outer, const Moments& material,
                          const FloatOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throwError(ErrorCode::kBadOptions, why);
  if (!(material.v > 0.0)) throwError(ErrorCode::kBadInput, "float: no material");
  FloatFigures f;
  f.mass_g = o.density_g_cm3 * material.v * 1e-3;
  f.displaced_mm3 = material.v * o.density_g_cm3 / o.fluid_density_g_cm3;
  f.com = material.centreOfMass();
  Eigen::Vector3d lo, hi;
  if (!outer.bounds(&lo, &hi)) throwError(ErrorCode::kBadInput, "float: no outer surface");
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Waterline up = floatAt(outer, z, f.displaced_mm3);
  f.envelope_mm3 = up.submerged ? up.cut.below.v : cutBelow(outer, z, hi.z() + 1.0).below.v;
  if (!(f.envelope_mm3 > 0.0)) throwError(ErrorCode::kBadInput, "float: the envelope is empty");
  f.floats = !up.submerged;
  f.reserve = 1.0 - f.displaced_mm3 / f.envelope_mm3;
  f.waterline_z_mm = up.d;
  f.draft_mm = up.d - lo.z();
  f.buoyancy = up.cut.below.v > 0.0 ? up.cut.below.centreOfMass() : f.com;
  f.heel_offset_mm = (f.com.head<2>() - f.buoyancy.head<2>()).norm();
  f.waterplane_area_mm2 = up.cut.area_mm2;
  f.waterplane_least_mm4 = up.cut.least_second_mm4;
  f.weakest_axis = up.cut.least_axis;
  f.bg_mm = f.com.z() - f.buoyancy.z();
  const double vs = up.cut.below.v;
  f.gm_mm = vs > 0.0 ? f.waterplane_least_mm4 / vs - f.bg_mm : -f.bg_mm;
  // Heeled by theta about the weakest axis u: in the body's frame the water's up is
  // R(u, -theta) z. Buoyancy acts along it through B(theta); its moment about G along -u
  // rights the body: GZ = -((B - G) x n) . u.
  const Eigen::Vector3d u = f.weakest_axis;
  const int steps = int(std::floor(90.0 / o.heel_step_deg + 1e-9));
  for (int k = 0; k <= steps; ++k) {
    const double deg = std::min(90.0, k * o.heel_step_deg);
    f.heel_deg.push_back(deg);
    for (int side : {1, -1}) {
      const Eigen::Vector3d n = rotate(z, u, -side * deg * kPi / 180.0);
      double gz = 0.0;
      if (k > 0 && f.floats) {
        const Waterline w = floatAt(outer, n, f.displaced_mm3);
        const Eigen::Vector3d b = w.cut.below.v > 0.0 ? w.cut.below.centreOfMass() : f.com;
        gz = -side * ((b - f.com).cross(n)).dot(u);
      }
      (side > 0 ? f.gz_plus_mm : f.gz_minus_mm).push_back(gz);
    }
  }
  for (size_t k = 1; k < f.heel_deg.size() && !f.vanishing_deg; ++k) {
    for (const auto* gz : {&f.gz_plus_mm, &f.gz_minus_mm}) {
      const double a = (*gz)[k - 1], b = (*gz)[k];
      if (b > 0.0) continue;
      // Between the steps; an arm that is not positive at the first step: unstable upright.
      const double t = (k == 1 || !(a > 0.0)) ? 0.0 : a / (a - b);
      const double at = f.heel_deg[k - 1] + t * (f.heel_deg[k] - f.heel_deg[k - 1]);
      f.vanishing_deg = f.vanishing_deg ? std::min(*f.vanishing_deg, at) : at;
    }
  }
  return f;
}

std::vector<std::string> floatFailures(const FloatFigures& f, double tol_mm, double min_gm_mm,
                                       double up_to_deg, double min_reserve) {
  std::vector<std::string> out;
  if (!f.floats) {
    out.push_back(formatText("it sinks: its %.4g g displace %.6g mm^3 of fluid, more than its "
                             "envelope's %.6g mm^3",
                             f.mass_g, f.displaced_mm3, f.envelope_mm3));
    return out;
  }
  if (!(f.reserve >= min_reserve))
    out.push_back(formatText("%.1f %% of its volume above the water (required %.3g %%)",
                             100.0 * f.reserve, 100.0 * min_reserve));
  if (!(f.heel_offset_mm <= tol_mm))
    out.push_back(formatText("centre of mass %.3f mm beside the centre of buoyancy (tolerance "
                             "%g mm): it floats heeled or trimmed",
                             f.heel_offset_mm, tol_mm));
  if (!(f.gm_mm >= min_gm_mm))
    out.push_back(formatText("metacentric height %.3f mm (required %.3g mm)", f.gm_mm, min_gm_mm));
  for (size_t k = 1; k < f.heel_deg.size() && f.heel_deg[k] <= up_to_deg + 1e-9; ++k)
    if (!(f.gz_plus_mm[k] > 0.0 && f.gz_minus_mm[k] > 0.0)) {
      out.push_back(formatText("the righting arm is not positive at %g deg of heel (required up "
                               "to %g deg)",
                               f.heel_deg[k], up_to_deg));
      break;
    }
  return out;
}

nlohmann::ordered_json floatFiguresJson(const FloatFigures& f, const Eigen::Vector3d& origin) {
  using J = nlohmann::ordered_json;
  J j;
  j["floats"] = f.floats;
  j["mass_g"] = f.mass_g;
  j["displaced_mm3"] = f.displaced_mm3;
  j["envelope_mm3"] = f.envelope_mm3;
  j["reserve_fraction"] = f.reserve;
  j["waterline_z_mm"] = toInputFrame(f.waterline_z_mm, origin.z());
  j["draft_mm"] = f.draft_mm;
  j["com_mm"] = vec(toInputFrame(f.com, origin));
  j["buoyancy_mm"] = vec(toInputFrame(f.buoyancy, origin));
  j["heel_offset_mm"] = f.heel_offset_mm;
  j["waterplane_area_mm2"] = f.waterplane_area_mm2;
  j["waterplane_least_mm4"] = f.waterplane_least_mm4;
  j["weakest_axis"] = vec(f.weakest_axis);
  j["bg_mm"] = f.bg_mm;
  j["gm_mm"] = f.gm_mm;
  j["heel_deg"] = f.heel_deg;
  j["gz_plus_mm"] = f.gz_plus_mm;
  j["gz_minus_mm"] = f.gz_minus_mm;
  j["vanishing_deg"] = f.vanishing_deg ? J(*f.vanishing_deg) : J(nullptr);
  return j;
}

TriMesh outerEnvelope(const TriMesh& mesh) {
  const MeshTopology t = analyzeTopology(mesh);
  TriMesh out;
  out.vertices = mesh.vertices;
  for (const ShellInfo& s : t.shells)
    if (s.signed_volume_mm3 > 0.0)
      for (const int32_t tri : s.triangles) out.triangles.push_back(mesh.triangles[size_t(tri)]);
  return out;
}

}  // namespace sfcarve
