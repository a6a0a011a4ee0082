// The shapes of vdb_samples/ (docs/samples.md): signed distance functions of primitives, world
// mm, +z up, and the sample description gen_samples.cc meshes and checks.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace samples {

using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

using Sdf = std::function<double(const Vector3d&)>;

inline double deg(double d) { return d * kPi / 180.0; }

// Exact distance to a capsule (segment a-b, radius r).
inline double capsule(const Vector3d& p, const Vector3d& a, const Vector3d& b, double r) {
  const Vector3d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm() - r;
}

inline double sphere(const Vector3d& p, const Vector3d& c, double r) {
  return (p - c).norm() - r;
}

// Ellipsoid with semi-axes `s` in the frame `rot` (columns = axes), centred at c. The bound
// k0 (k0 - 1) / k1 is exact on the surface and a good distance estimate near it.
inline double ellipsoid(const Vector3d& p, const Vector3d& c, const Eigen::Matrix3d& rot,
                 const Vector3d& s) {
  const Vector3d q = rot.transpose() * (p - c);
  const double k0 = q.cwiseQuotient(s).norm();
  const double k1 = q.cwiseQuotient(s.cwiseProduct(s)).norm();
  return k1 > 0 ? k0 * (k0 - 1.0) / k1 : -s.minCoeff();
}

// Intersection with the half-space above the ground plane z = 0.
inline double aboveGround(double d, const Vector3d& p) { return std::max(d, -p.z()); }

// Signed distance (2D) to a simple closed polygon: exact distance to its edges, negative
// inside (crossing number).
inline double polygonSdf(const std::vector<Vector2d>& poly, const Vector2d& q) {
  double d2 = std::numeric_limits<double>::infinity();
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vector2d a = poly[j], b = poly[i], ab = b - a;
    const double t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    d2 = std::min(d2, (q - (a + t * ab)).squaredNorm());
    if ((a.y() > q.y()) != (b.y() > q.y()) &&
        q.x() < a.x() + (q.y() - a.y()) / (b.y() - a.y()) * ab.x())
      inside = !inside;
  }
  return inside ? -std::sqrt(d2) : std::sqrt(d2);
}

// Body of revolution about the local z axis: `profile` lists (r, z) points with r >= 0 from
// the bottom of the axis to its top (first and last on the axis); the polygon is closed by its
// mirror image, so the distance is exact. p is in the local frame.
inline double revolved(const std::vector<Vector2d>& profile, const Vector3d& p) {
  std::vector<Vector2d> poly = profile;
  for (size_t i = profile.size(); i-- > 0;)
    if (profile[i].x() > 0) poly.emplace_back(-profile[i].x(), profile[i].y());
  return polygonSdf(poly, Vector2d(std::hypot(p.x(), p.y()), p.z()));
}

// Sample kinds: stand, spin (a top, axis z) or yoyo (axis x through the bounding-box centre).
enum class Kind { kStand, kSpin, kYoyo, kFloat };

struct Sample {
  std::string name;
  std::string what;
  bool stand;  // stand sample (else spin)
  Sdf sdf;
  Vector3d lo, hi;  // bounds of the solid, world mm
  Kind kind = Kind::kStand;
  // Spin / yoyo samples added with the spin goal: checked against the spin goal (the solid
  // misses it), written without a .vdb.
  bool strict_spin = false;
};


// Exact distance to a box of centre c and half extents h with edges rounded by r (<= h).
inline double roundedBox(const Vector3d& p, const Vector3d& c, const Vector3d& h, double r) {
  const Vector3d q = (p - c).cwiseAbs() - (h - Vector3d::Constant(r));
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - r;
}

// The float samples (float_samples.cc): shapes that sink solid and float upright carved.
std::vector<Sample> floatSamples();

}  // namespace samples
