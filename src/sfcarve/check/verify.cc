// verifyMesh: welding and input checks, topology, mass properties, the printability stage
// (verify_print.h) and the stand / spin figures. The report's text forms: verify_report.cc.
#include "sfcarve/check/verify.h"

#include <algorithm>
#include <cmath>

#include "sfcarve/geometry/body.h"
#include "sfcarve/geometry/hydrostatics.h"
#include "sfcarve/core/error.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/check/verify_print.h"
#include "sfcarve/check/verify_report.h"
#include "sfcarve/check/detail/spin_limits.h"

namespace sfcarve {

bool VerifyOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!std::isfinite(layer_mm) || layer_mm <= 0.0 || layer_mm > 100.0)
    return fail("layer height must be in (0, 100] mm");
  if (!std::isfinite(pixel_mm) || pixel_mm <= 0.0 || pixel_mm > 100.0)
    return fail("pixel size must be in (0, 100] mm");
  if (!std::isfinite(max_overhang_deg) || max_overhang_deg < 0.0 || max_overhang_deg > 89.0)
    return fail("max overhang must be in [0, 89] degrees");
  if (!std::isfinite(contact_eps_mm) || contact_eps_mm < 0.0 || contact_eps_mm > 100.0)
    return fail("contact eps must be in [0, 100] mm");
  if (const char* m = detail::spinLimitsError(max_spin_energy, max_axis_angle_deg,
                                              max_com_offset_mm, spin_axis, spin_point))
    return fail(m);
  if (worst_layers < 0 || worst_layers > 1000) return fail("worst layers must be in [0, 1000]");
  if (floating && !float_options.IsValid(error)) return false;
  if (floating && (!(float_tol_mm > 0.0) || !std::isfinite(float_tol_mm)))
    return fail("the float tolerance must be > 0 mm");
  if (!std::isfinite(min_gm_mm)) return fail("the least metacentric height must be finite");
  if (!(float_reserve >= 0.0 && float_reserve < 0.9))
    return fail("the float reserve must be in [0, 0.9)");
  if (!std::isfinite(min_margin_mm) || min_margin_mm < 0.0) return fail("VerifyOptions::min_margin_mm must be >= 0 mm");
  return true;
}

VerifyReport verifyMesh(const TriMesh& input, const VerifyOptions& options,
                        const RunContext& run) {
  std::string err;
  if (!options.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  if (input.triangles.empty()) throwError(ErrorCode::kBadInput, "mesh has no triangles");
  for (const auto& v : input.vertices)
    if (!v.allFinite()) throwError(ErrorCode::kBadInput, "mesh has NaN or infinite coordinates");
  for (const auto& t : input.triangles)
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || size_t(t[k]) >= input.vertices.size())
        throwError(ErrorCode::kBadInput, "mesh has a triangle with an invalid vertex index");

  VerifyReport rep;
  rep.options = options;
  const TriMesh mesh = weldVertices(input, 0.0);
  if (mesh.triangles.empty()) throwError(ErrorCode::kBadInput, "mesh has no valid triangles");

  // 1. Topology.
  const MeshTopology topo = analyzeTopology(mesh);
  VerifyTopology& T = rep.topology;
  T.vertices = mesh.vertices.size();
  T.triangles = mesh.triangles.size();
  T.boundary_edges = topo.boundary_edges;
  T.nonmanifold_edges = topo.nonmanifold_edges;
  T.misoriented_edges = topo.misoriented_edges;
  T.degenerate_triangles = topo.degenerate_triangles;
  T.closed = topo.closed();
  T.oriented = topo.oriented();
  std::vector<uint8_t> outer(mesh.triangles.size(), 1);
  for (const auto& s : topo.shells) {
    T.shells.push_back({s.triangles.size(), s.signed_volume_mm3, s.is_void});
    if (s.is_void) {
      ++T.void_shells;
      for (int32_t t : s.triangles)
        if (t >= 0 && size_t(t) < outer.size()) outer[t] = 0;
    }
  }
  if (!T.closed)
    rep.failures.push_back(
        formatText("mesh is not closed: %zu boundary edges, %zu non-manifold edges",
                   T.boundary_edges, T.nonmanifold_edges));
  if (!T.oriented)
    rep.failures.push_back(
        formatText("mesh is not consistently oriented: %zu edges used twice in the same direction",
                   T.misoriented_edges));

  // 2. Mass properties.
  const Moments m = meshMoments(mesh);
  VerifyMass& M = rep.mass;
  M.volume_mm3 = m.v;
  if (m.v > 0.0) {
    M.centre_of_mass = m.centreOfMass();
    M.inertia = m.inertia();
    const Principal pr = principal(M.inertia);
    M.principal_moments = pr.moments;
    M.principal_axes = pr.axes;
  } else {
    rep.failures.push_back(formatText("enclosed volume is not positive (%.6g mm^3)", m.v));
  }

  // 3. Printability.
  rep.print = checkPrintability(mesh, outer, options, run);
  const VerifyPrint& P = rep.print;
  if (P.islands_void.regions > 0)
    rep.failures.push_back(defectFailure("islands over voids", P.islands_void));
  if (P.overhang_void.regions > 0)
    rep.failures.push_back(defectFailure("overhang over voids", P.overhang_void));

  // 4. Standing and spinning.
  ContactOptions co;
  co.eps_mm = options.contact_eps_mm;
  co.section = true;
  if (options.stand || options.spin) {
    const ContactRegion cr = contactRegion(mesh, co);
    const Eigen::Vector2d com_xy = M.centre_of_mass.head<2>();
    if (options.stand) {
      rep.has_stand = true;
      VerifyStand& S = rep.stand;
      S.ground_z_mm = cr.ground_z;
      S.support_polygon = cr.hull;
      S.support_area_mm2 = cr.area_mm2;
      S.contact_centre_mm = cr.centroid;
      S.com_xy_mm = com_xy;
      S.margin_mm = signedMargin(cr.hull, com_xy);
      S.stands = m.v > 0.0 && S.margin_mm > 0.0 && S.margin_mm >= options.min_margin_mm;
      if (!S.stands && S.margin_mm > 0.0)
        rep.failures.push_back(formatText(
            "centre of mass (%.3f, %.3f) is only %.3f mm inside the support polygon "
            "(--min-margin %.3f mm)",
            com_xy.x(), com_xy.y(), S.margin_mm, options.min_margin_mm));
      else if (!S.stands)
        rep.failures.push_back(formatText(
            "centre of mass (%.3f, %.3f) is outside the support polygon (margin %.3f mm)",
            com_xy.x(), com_xy.y(), S.margin_mm));
    }
    if (options.spin) {
      rep.has_spin = true;
      VerifySpin& W = rep.spin;
      W.pointed = cr.pointed();
      W.axis = options.spin_axis;
      const int a = W.axis, b = (a + 1) % 3, c = (a + 2) % 3;
      if (options.spin_point) {
        W.axis_point_mm = *options.spin_point;
      } else if (a != 2) {
        Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
        mesh.bounds(&lo, &hi);
        W.axis_point_mm = 0.5 * (lo + hi);  // the bounding-box centre
      } else if (W.pointed) {
        // The lowest point (mean of the vertices at the lowest z).
        Eigen::Vector2d sum(0, 0);
        int n = 0;
        for (const auto& v : mesh.vertices)
          if (v.z() == cr.ground_z) {
            sum += v.head<2>();
            ++n;
          }
        const Eigen::Vector2d xy = n > 0 ? Eigen::Vector2d(sum / n) : cr.centroid;
        W.axis_point_mm = Eigen::Vector3d(xy.x(), xy.y(), cr.ground_z);
      } else {
        W.axis_point_mm = Eigen::Vector3d(cr.centroid.x(), cr.centroid.y(), cr.ground_z);
      }
      W.spin_point_mm = W.axis_point_mm.head<2>();
      const Eigen::Matrix3d& I = M.inertia;
      const Eigen::Vector3d axis = M.principal_axes.col(2);
      W.axis_angle_deg = std::acos(std::min(1.0, std::abs(axis[a]))) * 180.0 / M_PI;
      Eigen::Vector3d off = M.centre_of_mass - W.axis_point_mm;
      off[a] = 0.0;
      W.com_offset_mm = off.norm();
      const double i33 = I(a, a);
      if (i33 > 0.0) {
        W.e_spin = (I(b, b) * I(b, b) + I(c, c) * I(c, c) + 2.0 * I(b, c) * I(b, c)) / (i33 * i33);
        W.e_axis = (I(b, a) * I(b, a) + I(c, a) * I(c, a)) / (i33 * i33);
      }
      const char* axis_name = a == 0 ? "x" : a == 1 ? "y" : "z";
      if (options.max_spin_energy > 0.0 && !(W.e_spin <= options.max_spin_energy))
        rep.failures.push_back(
            formatText("spin energy %.4f exceeds %.4f", W.e_spin, options.max_spin_energy));
      if (options.max_axis_angle_deg > 0.0 && !(W.axis_angle_deg <= options.max_axis_angle_deg))
        rep.failures.push_back(formatText("largest principal axis is %.3f deg from %s (limit %.3f)",
                                          W.axis_angle_deg, axis_name, options.max_axis_angle_deg));
      if (options.max_com_offset_mm > 0.0 && !(W.com_offset_mm <= options.max_com_offset_mm))
        rep.failures.push_back(formatText("centre of mass is %.4f mm from the spin axis (limit %.4f)",
                                          W.com_offset_mm, options.max_com_offset_mm));
    }
  }
  // 5. Floating.
  if (options.floating && m.v > 0.0) {
    rep.has_float = true;
    Eigen::Vector3d lo, hi;
    mesh.bounds(&lo, &hi);
    rep.min_gm_mm = options.min_gm_mm >= 0.0 ? options.min_gm_mm : 0.02 * (hi.z() - lo.z());
    rep.floating = floatFigures(outerEnvelope(mesh), m, options.float_options);
    for (const std::string& f :
         floatFailures(rep.floating, options.float_tol_mm, rep.min_gm_mm, 45.0,
                       options.float_reserve))
      rep.failures.push_back(f);
  }
  return rep;
}

}  // namespace sfcarve
