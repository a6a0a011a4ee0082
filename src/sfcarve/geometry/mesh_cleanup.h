// Exact clean-up operations on indexed triangle meshes given as a point list plus triangles
// (index triples): welding, cancelling faces, pinch detection, cap repair and planar
// simplification. Used by the void mesher (voids.h, on index-space points) and by
// weldVertices (topology.h, on world mm). The operations do not care which space the points
// are in; every tolerance below is in the units of the points given. All are deterministic:
// results depend only on the input order, never on hashing or thread count.
#pragma once
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace sfcarve {

using TriangleList = std::vector<std::array<int32_t, 3>>;  // indices into a point list

// The representative of every point (rep[i] is a point index, rep[i] <= i, and
// rep[rep[i]] == rep[i]). tol > 0: points are visited in index order and each joins the
// earliest representative within distance `tol` (Euclidean), else becomes one itself; so a
// point may be farther than tol from points that joined the same representative. tol <= 0
// (or NaN): exact, points with identical coordinates (-0 and +0 equal) join the first one.
std::vector<int32_t> weldPoints(const std::vector<Eigen::Vector3d>& points, double tol);

// weldPoints (tol > 0) that can then move some points and weld again locally: after Move the
// representatives are those weldPoints gives for the moved point list, but only the points
// within tol of a moved point (old or new position) or of a point whose role (representative
// or not) changed are looked at again. `points` is referenced, must outlive the welder and is
// not changed by it: moved points keep their new positions inside (Position).
class PointWelder {
 public:
  PointWelder(const std::vector<Eigen::Vector3d>& points, double tol);
  // The representative of every point (weldPoints of the current positions).
  const std::vector<int32_t>& rep() const { return rep_; }
  // The current position of point i.
  const Eigen::Vector3d& Position(int32_t i) const;
  // Moves points ids[k] to positions[k] (ids distinct) and welds again. Returns the points
  // whose representative changed (ascending) and, in *old_rep, their previous representatives.
  std::vector<int32_t> Move(const std::vector<int32_t>& ids,
                            const std::vector<Eigen::Vector3d>& positions,
                            std::vector<int32_t>* old_rep);

 private:
  struct Impl;
  std::vector<int32_t> rep_;
  std::shared_ptr<Impl> impl_;
};

// A triangle list over a point list seen through representatives rep (triangle (a, b, c)
// becomes (rep[a], rep[b], rep[c])): which mapped triangles dropDegenerateAndCancelling keeps and
// the nonManifoldPoints of those, updated locally (only around the changed points) when some
// representatives change. `tris` is referenced and must outlive this.
class WeldedTriangles {
 public:
  WeldedTriangles(const TriangleList& tris, const std::vector<int32_t>& rep);
  // rep: the new representatives; changed: the points whose representative changed
  // (ascending), old_rep: their previous ones.
  void Update(const std::vector<int32_t>& rep, const std::vector<int32_t>& changed,
              const std::vector<int32_t>& old_rep);
  // nonManifoldPoints(Kept(rep), rep.size()).
  const std::vector<uint8_t>& bad() const { return bad_; }
  // dropDegenerateAndCancelling of the mapped list, for the current representatives rep.
  TriangleList Kept(const std::vector<int32_t>& rep) const;

 private:
  const TriangleList& tris_;
  std::vector<uint8_t> keep_, bad_;
};

// Drops triangles with a repeated index, then cancelling pairs: two triangles on the same
// three indices with opposite orientation (a zero-volume fin) are both dropped. Pairs are
// matched in input order; duplicates of the same orientation are kept. Survivors keep their
// input order and vertex order.
TriangleList dropDegenerateAndCancelling(const TriangleList& tris);

// Flags (1) the points where the surface is not a 2-manifold: both ends of every edge used by
// more than two triangles, and every other point with at least three triangles whose
// triangles do not form one closed, consistently oriented fan (two sheets touching at a
// point). Points with one or two triangles are not flagged by the fan test.
// `num_points` is the size of the point list.
std::vector<uint8_t> nonManifoldPoints(const TriangleList& tris, size_t num_points);

// Removes caps: a triangle (a, b, c) whose points are collinear (|ab x ac| <= 1e-9 times its
// longest edge squared), with longest edge ab, is removed together with the triangle (b, a, d)
// on the other side of ab, which is split at c into (b, c, d) and (c, a, d). The surface as a
// point set and its orientation are unchanged (c lies on ab). A cap is left alone when ab has
// no opposite triangle, d == c, the edge cd exists already, or a new triangle would be
// collinear itself; a triangle takes part in one split per pass, at most 4 passes.
// Returns the number of caps removed.
size_t repairCaps(const std::vector<Eigen::Vector3d>& points, TriangleList* tris);

// Planar simplification for surfaces made of axis-aligned planar pieces (e.g. a union of boxes
// triangulated at sample resolution). A point u is removed by the half-edge collapse u -> w
// (triangles on edge uw dropped, u replaced by w in the others) when:
//   * every triangle around u lies in an axis-aligned plane (the three points share that
//     coordinate within plane_tol), at most two planes meet at u and each is faced from one
//     side: flat regions and straight creases, never corners or points off those planes;
//   * w lies in every plane around u (so on a crease, w is a neighbour along the crease);
//   * u's triangles form one closed fan; u and w have exactly two common neighbours, the
//     points l, r before and after w in u's fan, and l, r each have more than 3 triangles;
//   * every moved triangle keeps its orientation in its plane and the sine of its smallest
//     angle stays above 1e-3 (so float32 rounding cannot make it degenerate). Among valid
//     targets w the one with the largest such sine is taken.
// The collapsed fan tiles the same polygon, so the surface as a point set does not move (same
// volume and moments, no new intersections); the points used are a subset of the input's
// (`points` is not changed; removed points are just no longer referenced). An isolated box
// becomes 12 triangles on its 8 corners. Points are visited in index order, in passes until
// one changes nothing (at most 16). Returns the number of collapses.
size_t simplifyPlanar(const std::vector<Eigen::Vector3d>& points, TriangleList* tris,
                      double plane_tol = 1e-7);

// Drops the points no triangle uses and renumbers the rest by first use (triangle order,
// corner order). Returns, per new index, the old one; rewrites *tris.
std::vector<int32_t> compactPoints(TriangleList* tris, size_t num_points);

}  // namespace sfcarve
