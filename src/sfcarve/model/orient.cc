#include "sfcarve/model/orient.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "sfcarve/core/error.h"
#include "sfcarve/core/union_find.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/model/detail/hull_cgal.h"

namespace sfcarve {

const char* orientModeName(OrientMode mode) {
  switch (mode) {
    case OrientMode::kNone:
      return "none";
    case OrientMode::kSettle:
      return "settle";
    case OrientMode::kRotation:
      return "rotation";
  }
  return "none";
}

bool OrientOptions::IsValid(std::string* error) const {
  if (mode != OrientMode::kRotation) return true;
  const bool finite = rotation.allFinite();
  if (!finite || !(rotation.transpose() * rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      !(std::abs(rotation.determinant() - 1.0) <= 1e-9)) {
    if (error) *error = "the pose's rotation matrix is not a rotation (orthonormal, determinant 1)";
    return false;
  }
  return true;
}

namespace {

constexpr double kPi = 3.14159265358979323846;
double degrees(double rad) { return rad * 180.0 / kPi; }

// The hull's faces (coplanar triangles merged) with the vertex ids of each face.
struct Faces {
  std::vector<HullFace> faces;
  std::vector<std::vector<int32_t>> ids;  // per face, ascending
};

Faces mergeFaces(const detail::Hull3& h) {
  const size_t nt = h.triangles.size();
  std::vector<Eigen::Vector3d> an(nt);  // area vectors (twice the area, outward)
  for (size_t t = 0; t < nt; ++t) {
    const auto& tri = h.triangles[t];
    const Eigen::Vector3d& a = h.vertices[size_t(tri[0])];
    an[t] = (h.vertices[size_t(tri[1])] - a).cross(h.vertices[size_t(tri[2])] - a);
  }
  // Adjacent triangles (sharing an edge) whose normals differ by less than the merge angle.
  UnionFind uf(nt);
  std::map<std::pair<int32_t, int32_t>, int32_t> edge_face;
  const double cos_merge = std::cos(kHullFaceMergeRad);
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      int32_t a = h.triangles[t][size_t(k)], b = h.triangles[t][size_t((k + 1) % 3)];
      if (a > b) std::swap(a, b);
      const auto it = edge_face.find({a, b});
      if (it == edge_face.end()) {
        edge_face[{a, b}] = int32_t(t);
        continue;
      }
      const Eigen::Vector3d& u = an[size_t(it->second)];
      const Eigen::Vector3d& v = an[t];
      if (u.dot(v) >= cos_merge * u.norm() * v.norm()) uf.unite(it->second, int32_t(t));
    }
  Faces out;
  std::vector<int32_t> face_of(nt, -1);
  std::vector<Eigen::Vector3d> area(nt, Eigen::Vector3d::Zero()),
      moment(nt, Eigen::Vector3d::Zero());
  std::vector<double> twice(nt, 0.0);  // per face: twice its area
  for (size_t t = 0; t < nt; ++t) {
    const int32_t root = uf.find(int32_t(t));
    if (face_of[size_t(root)] < 0) {
      face_of[size_t(root)] = int32_t(out.faces.size());
      out.faces.emplace_back();
      out.ids.emplace_back();
    }
    const size_t f = size_t(face_of[size_t(root)]);
    const auto& tri = h.triangles[t];
    const Eigen::Vector3d c =
        (h.vertices[size_t(tri[0])] + h.vertices[size_t(tri[1])] + h.vertices[size_t(tri[2])]) / 3;
    area[f] += an[t];
    twice[f] += an[t].norm();
    moment[f] += an[t].norm() * c;
    for (int32_t v : tri) out.ids[f].push_back(v);
  }
  for (size_t f = 0; f < out.faces.size(); ++f) {
    auto& ids = out.ids[f];
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    HullFace& face = out.faces[f];
    face.normal = area[f].normalized();
    face.area_mm2 = 0.5 * twice[f];
    face.centroid =
        twice[f] > 0 ? Eigen::Vector3d(moment[f] / twice[f]) : h.vertices[size_t(ids[0])];
    face.vertices = ids.size();
    face.tilt_deg = degrees(std::acos(std::clamp(-face.normal.z(), -1.0, 1.0)));
  }
  return out;
}

struct Hull {
  detail::Hull3 h;
  Faces f;
};

Hull hullOf(const TriMesh& mesh) {
  Hull r;
  r.h = detail::convexHull3(mesh.vertices);
  if (r.h.triangles.empty())
    throwError(ErrorCode::kBadInput,
               "the model is flat: its points span no volume, so it has no face to stand on");
  r.f = mergeFaces(r.h);
  return r;
}

// The face whose normal `rotation` turns nearest to -z.
size_t downFace(const Faces& f, const Eigen::Matrix3d& rotation) {
  size_t best = 0;
  double best_down = -2.0;
  for (size_t i = 0; i < f.faces.size(); ++i) {
    const double down = -(rotation * f.faces[i].normal).z();
    if (down > best_down) {
      best_down = down;
      best = i;
    }
  }
  return best;
}

// The com's signed distance inside face i, both turned by `rotation` (the face then lies flat).
double faceMargin(const Hull& hull, size_t i, const Eigen::Matrix3d& rotation,
                  const Eigen::Vector3d& com) {
  std::vector<Eigen::Vector2d> pts;
  for (int32_t v : hull.f.ids[i]) pts.push_back((rotation * hull.h.vertices[size_t(v)]).head<2>());
  return signedMargin(convexHull(pts), (rotation * com).head<2>());
}

// The closest point of the convex polygon `poly` (CCW; 1 or 2 points allowed) to q, and
// whether it lies inside an edge (else at a vertex).
Eigen::Vector2d closestOnPolygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& q,
                                 bool* on_edge) {
  *on_edge = false;
  if (poly.size() == 1) return poly[0];
  Eigen::Vector2d best = poly[0];
  double best_d = std::numeric_limits<double>::infinity();
  const size_t n = poly.size() == 2 ? 1 : poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
    const Eigen::Vector2d e = b - a;
    const double t = std::clamp((q - a).dot(e) / e.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector2d p = a + t * e;
    const double d = (q - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = p;
      *on_edge = t > 1e-9 && t < 1 - 1e-9;
    }
  }
  return best;
}

// The smallest angle by which a rotation about the horizontal axis z x h through `pivot`
// (falling towards +h) brings a point above the ground (z > ground + tol) down to it; +inf
// when none lies ahead.
double touchAngle(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& pivot,
                  const Eigen::Vector2d& h, double tol) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& q : pts) {
    const Eigen::Vector3d w = q - pivot;
    if (w.z() <= tol) continue;
    const double phi = std::atan2(w.z(), w.x() * h.x() + w.y() * h.y());
    best = std::min(best, phi);
  }
  return best;
}

}  // namespace

ConvexHull convexHullOf(const TriMesh& mesh) {
  Hull h = hullOf(mesh);
  ConvexHull r;
  r.vertices = std::move(h.h.vertices);
  r.faces = std::move(h.f.faces);
  return r;
}

Eigen::Matrix3d rotationOntoGround(const Eigen::Vector3d& normal) {
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d axis(-n.y(), n.x(), 0.0);  // n x (-z)
  const double s = axis.norm(), c = -n.z();
  if (s < 1e-15) {
    if (c > 0) return Eigen::Matrix3d::Identity();
    return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();  // a half turn about x
  }
  return Eigen::AngleAxisd(std::atan2(s, c), axis / s).toRotationMatrix();
}

void rotationAxisAngle(const Eigen::Matrix3d& rotation, Eigen::Vector3d* axis, double* angle_deg) {
  const Eigen::AngleAxisd aa(rotation);
  *angle_deg = degrees(aa.angle());
  *axis = aa.angle() > 0 ? aa.axis() : Eigen::Vector3d::UnitZ();
}

TriMesh rotatedMesh(const TriMesh& mesh, const Eigen::Matrix3d& rotation) {
  TriMesh out = mesh;
  for (auto& v : out.vertices) v = rotation * v;
  return out;
}

OrientResult settle(const TriMesh& mesh, const Eigen::Vector3d& com_mm, const RunContext& run) {
  const auto t0 = std::chrono::steady_clock::now();
  run.throwIfCancelled();
  const Hull hull = hullOf(mesh);
  OrientResult r;
  r.mode = OrientMode::kSettle;
  r.hull_vertices = hull.h.vertices.size();
  r.hull_faces = hull.f.faces.size();
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  mesh.bounds(&lo, &hi);
  // Points within tol of the lowest one touch the ground (float input puts the corners of a
  // face off its plane by ~1e-7 of the size).
  const double tol = 1e-6 * (hi - lo).norm();
  std::vector<Eigen::Vector3d> pts = hull.h.vertices;
  Eigen::Vector3d c = com_mm;
  Eigen::Matrix3d turned = Eigen::Matrix3d::Identity();  // the tips so far, composed
  // Each tip lowers the centre of mass, so the tipping ends; a bound for safety (a finely
  // tessellated round model takes a tip per facet it rolls over).
  constexpr int kMaxTips = 100000;
  for (int tip = 0;; ++tip) {
    if (tip == kMaxTips)
      throwError(ErrorCode::kBadInput, "the model did not come to rest within 100000 tips");
    run.throwIfCancelled();
    double ground = std::numeric_limits<double>::infinity();
    for (const auto& p : pts) ground = std::min(ground, p.z());
    std::vector<Eigen::Vector2d> touching;
    for (const auto& p : pts)
      if (p.z() <= ground + tol) touching.push_back(p.head<2>());
    const std::vector<Eigen::Vector2d> support = convexHull(touching);
    const Eigen::Vector2d q = c.head<2>();
    if (support.size() >= 3 && signedMargin(support, q) >= -tol) break;  // at rest
    bool on_edge = false;
    const Eigen::Vector2d b = closestOnPolygon(support, q, &on_edge);
    const Eigen::Vector3d pivot(b.x(), b.y(), ground);
    // The directions it may fall in: towards the centre of mass; balanced over the support (an
    // unstable rest), the one of least tip: across the edge either way, or from a vertex
    // towards the hull point of least elevation seen from it (the first to touch that way: any
    // other point's angle in that direction is at least its own elevation).
    std::vector<Eigen::Vector2d> dirs;
    if ((q - b).norm() > tol) {
      dirs.push_back((q - b).normalized());
    } else if (support.size() >= 2) {
      const Eigen::Vector2d e = (support[1] - support[0]).normalized();
      dirs.push_back({-e.y(), e.x()});
      dirs.push_back({e.y(), -e.x()});
      on_edge = true;
    } else {
      double least = std::numeric_limits<double>::infinity();
      for (const auto& p : pts) {
        const Eigen::Vector2d d = p.head<2>() - b;
        const double elevation = std::atan2(p.z() - ground, d.norm());
        if (d.norm() > tol && p.z() > ground + tol && elevation < least) {
          least = elevation;
          dirs.assign(1, d.normalized());
        }
      }
    }
    double theta = std::numeric_limits<double>::infinity();
    Eigen::Vector2d h = Eigen::Vector2d::UnitX();
    for (const auto& d : dirs) {
      const double a = touchAngle(pts, pivot, d, tol);
      if (a < theta) {
        theta = a;
        h = d;
      }
    }
    if (!std::isfinite(theta) || !(theta > 0))
      throwError(ErrorCode::kBadInput,
                 "the model cannot be settled: no hull point lies beyond its support");
    const Eigen::Vector3d axis(-h.y(), h.x(), 0.0);  // z x h: +h goes down
    const Eigen::Matrix3d step = Eigen::AngleAxisd(theta, axis).toRotationMatrix();
    for (auto& p : pts) p = pivot + step * (p - pivot);
    c = pivot + step * (c - pivot);
    turned = step * turned;
    r.steps.push_back({on_edge ? "edge" : "vertex", pivot, axis, degrees(theta)});
  }
  const size_t f = downFace(hull.f, turned);
  r.has_face = true;
  r.face = hull.f.faces[f];
  // Resting as given: nothing turns. Otherwise the smallest rotation that puts the face down.
  if (!r.steps.empty()) r.rotation = rotationOntoGround(r.face.normal);
  rotationAxisAngle(r.rotation, &r.axis, &r.angle_deg);
  r.face_margin_mm = faceMargin(hull, f, r.rotation, com_mm);
  r.com_mm = r.rotation * com_mm;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

OrientResult orientModel(const TriMesh& mesh, const OrientOptions& o, const RunContext& run) {
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  OrientResult r;
  if (o.mode == OrientMode::kNone) return r;
  const Eigen::Vector3d com = meshMoments(mesh).centreOfMass();
  if (o.mode == OrientMode::kSettle) return settle(mesh, com, run);
  const auto t0 = std::chrono::steady_clock::now();
  const Hull hull = hullOf(mesh);
  r.mode = OrientMode::kRotation;
  r.rotation = o.rotation;
  rotationAxisAngle(r.rotation, &r.axis, &r.angle_deg);
  r.hull_vertices = hull.h.vertices.size();
  r.hull_faces = hull.f.faces.size();
  const size_t f = downFace(hull.f, r.rotation);
  r.has_face = true;
  r.face = hull.f.faces[f];
  r.face_margin_mm = faceMargin(hull, f, r.rotation, com);
  r.com_mm = r.rotation * com;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sfcarve
