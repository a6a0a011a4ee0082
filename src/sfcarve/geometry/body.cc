#include "sfcarve/geometry/body.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace sfcarve {

Moments meshMoments(const TriMesh& mesh) {
  Moments m;
  Eigen::Vector3d lo, hi;
  if (!mesh.bounds(&lo, &hi)) return m;
  const Eigen::Vector3d r = 0.5 * (lo + hi);
  // Kahan-free but centred: each tetrahedron (r, a, b, c).
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[t[0]] - r;
    const Eigen::Vector3d b = mesh.vertices[t[1]] - r;
    const Eigen::Vector3d c = mesh.vertices[t[2]] - r;
    const double v = a.dot(b.cross(c)) / 6.0;
    const Eigen::Vector3d s = a + b + c;
    m.v += v;
    m.p += v * s / 4.0;
    m.pp += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  // Shift back: p = q + r.
  Moments out;
  out.v = m.v;
  out.p = m.p + m.v * r;
  out.pp = m.pp + r * m.p.transpose() + m.p * r.transpose() + m.v * r * r.transpose();
  return out;
}

Principal principal(const Eigen::Matrix3d& inertia) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(inertia);
  return {es.eigenvalues(), es.eigenvectors()};
}

static double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<Eigen::Vector2d> h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross2(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  h.resize(k - 1);
  return h;
}

static double segDist(const Eigen::Vector2d& q, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double L = ab.squaredNorm();
  double t = L > 0 ? (q - a).dot(ab) / L : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (q - (a + t * ab)).norm();
}

double signedMargin(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& q) {
  if (hull.empty()) return -std::numeric_limits<double>::infinity();
  if (hull.size() == 1) return -(q - hull[0]).norm();
  double d = std::numeric_limits<double>::infinity();
  bool inside = hull.size() >= 3;
  for (size_t i = 0; i < hull.size(); ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % hull.size()];
    d = std::min(d, segDist(q, a, b));
    if (cross2(a, b, q) < 0) inside = false;
  }
  return inside ? d : -d;
}

Eigen::Vector2d polygonCentroid(const std::vector<Eigen::Vector2d>& poly, double* area) {
  double A = 0.0;
  Eigen::Vector2d c(0, 0);
  if (poly.size() >= 3) {
    for (size_t i = 0; i < poly.size(); ++i) {
      const auto& a = poly[i];
      const auto& b = poly[(i + 1) % poly.size()];
      const double w = a.x() * b.y() - b.x() * a.y();
      A += w;
      c += w * (a + b);
    }
    A *= 0.5;
  }
  if (area) *area = std::abs(A);
  if (std::abs(A) > 1e-12) return c / (6.0 * A);
  Eigen::Vector2d mean(0, 0);
  for (const auto& p : poly) mean += p;
  return poly.empty() ? mean : Eigen::Vector2d(mean / double(poly.size()));
}

ContactRegion contactRegion(const TriMesh& mesh, const ContactOptions& options) {
  ContactRegion cr;
  if (mesh.vertices.empty()) return cr;
  if (options.section && sectionContact(mesh, options.eps_mm, &cr)) return cr;
  double zmin = std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices) zmin = std::min(zmin, v.z());
  cr.ground_z = zmin;
  const double zc = zmin + options.eps_mm;
  std::vector<Eigen::Vector2d> pts;
  for (const auto& v : mesh.vertices)
    if (v.z() <= zc) pts.emplace_back(v.x(), v.y());
  cr.hull = convexHull(pts);
  // Centre of the contact region: area centroid of the downward-facing triangles lying
  // entirely in the band; the hull's centroid when there are none (pointed or ridged bottom).
  double A = 0.0;
  Eigen::Vector2d c(0, 0);
  for (const auto& t : mesh.triangles) {
    const auto& a = mesh.vertices[t[0]];
    const auto& b = mesh.vertices[t[1]];
    const auto& d = mesh.vertices[t[2]];
    if (a.z() > zc || b.z() > zc || d.z() > zc) continue;
    const Eigen::Vector3d n = (b - a).cross(d - a);
    if (n.z() >= 0) continue;  // contact faces look down
    const double area = 0.5 * std::abs(n.z());
    A += area;
    c += area * Eigen::Vector2d((a.x() + b.x() + d.x()) / 3.0, (a.y() + b.y() + d.y()) / 3.0);
  }
  double hullArea = 0.0;
  const Eigen::Vector2d hc = polygonCentroid(cr.hull, &hullArea);
  cr.area_mm2 = hullArea;
  cr.centroid = A > 1e-12 ? Eigen::Vector2d(c / A) : hc;
  return cr;
}

}  // namespace sfcarve
