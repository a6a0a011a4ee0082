// Mass properties of a closed triangle mesh by the divergence theorem, and its ground contact.
// Only the mesh is used: this module knows nothing of lattices (verify depends on it).
#pragma once
#include <Eigen/Core>
#include <vector>

#include "sfcarve/core/mesh.h"
#include "sfcarve/core/moments.h"

namespace sfcarve {

// Exact moments of the region enclosed by a closed, consistently oriented mesh (outward
// normals positive; inward-facing void shells subtract). World mm. Computed about the
// bounding-box centre for precision and shifted back.
Moments meshMoments(const TriMesh& mesh);

// Principal moments (ascending) and axes (columns) of a symmetric inertia tensor.
struct Principal {
  Eigen::Vector3d moments;
  Eigen::Matrix3d axes;
};
Principal principal(const Eigen::Matrix3d& inertia);

// The ground-contact region. Band rule (section = false): the mesh points within eps_mm of the
// lowest z; its centre the area centroid of the downward-facing triangles in that band.
// Section rule (section = true, what a slicer prints: PrusaSlicer slices its first layer at half
// the layer's height, contact_section.cc): the support polygon is the convex hull of the
// closed mesh's cross-section at eps_mm above the lowest z, its centre the section's area
// centroid; the band rule where the section has no area (a pointed bottom, a height of 0).
struct ContactOptions {
  double eps_mm = 0.1;   // band height or section height above the lowest z, mm
  bool section = false;  // the section rule (see above)
};
struct ContactRegion {
  double ground_z = 0.0;                  // lowest z, mm
  std::vector<Eigen::Vector2d> hull;      // support polygon, CCW, xy mm (may be 1 or 2 points)
  Eigen::Vector2d centroid{0.0, 0.0};     // centre of the contact region, xy mm
  double area_mm2 = 0.0;                  // area of the support polygon
  bool pointed() const { return hull.size() < 3 || area_mm2 <= 1e-9; }
};
ContactRegion contactRegion(const TriMesh& mesh, const ContactOptions& options = {});

// The section rule's region (ContactOptions::section) at height_mm above the lowest z; false
// (and *region untouched) when the section has no area.
bool sectionContact(const TriMesh& mesh, double height_mm, ContactRegion* region);

// Convex hull (Andrew's monotone chain), CCW, no collinear points.
std::vector<Eigen::Vector2d> convexHull(std::vector<Eigen::Vector2d> points);

// Signed distance from q to the boundary of the convex polygon `hull` (CCW):
// positive inside, negative outside, mm. For a degenerate hull: minus the distance to it.
double signedMargin(const std::vector<Eigen::Vector2d>& hull, const Eigen::Vector2d& q);

// Area-weighted centroid of a simple polygon (CCW); the mean for fewer than 3 points.
Eigen::Vector2d polygonCentroid(const std::vector<Eigen::Vector2d>& poly, double* area = nullptr);

}  // namespace sfcarve
