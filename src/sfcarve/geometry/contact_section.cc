// The section rule of the ground contact (body.h, ContactOptions::section): the cross-section a
// slicer prints as the first layer.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "sfcarve/geometry/body.h"

namespace sfcarve {

bool sectionContact(const TriMesh& mesh, double height_mm, ContactRegion* region) {
  if (mesh.vertices.empty() || !(height_mm > 0) || !std::isfinite(height_mm)) return false;
  double zmin = std::numeric_limits<double>::infinity();
  for (const auto& v : mesh.vertices) zmin = std::min(zmin, v.z());
  const double z0 = zmin + height_mm;
  // Every triangle that crosses the plane gives one segment of the section's boundary. A point
  // counts as above when z >= z0 (so a vertex on the plane is not a crossing of its own). The
  // segment is directed along ez x n (n the outward normal): the section's interior is on its
  // left, so Green's theorem gives the section's area and centroid without chaining the loops
  // (holes and several islands come out signed right).
  std::vector<Eigen::Vector2d> pts;
  const Eigen::Vector2d ref(mesh.vertices[0].x(), mesh.vertices[0].y());  // for precision
  double a2 = 0.0;  // twice the signed area
  Eigen::Vector2d c6(0, 0);
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d* p[3] = {&mesh.vertices[size_t(t[0])], &mesh.vertices[size_t(t[1])],
                                   &mesh.vertices[size_t(t[2])]};
    int above = 0;
    for (const auto* q : p) above += q->z() >= z0;
    if (above == 0 || above == 3) continue;
    Eigen::Vector2d ends[2];
    int k = 0;
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d& a = *p[e];
      const Eigen::Vector3d& b = *p[(e + 1) % 3];
      if ((a.z() >= z0) == (b.z() >= z0)) continue;
      const double s = (z0 - a.z()) / (b.z() - a.z());
      const Eigen::Vector3d x = a + s * (b - a);
      if (k < 2) ends[k++] = Eigen::Vector2d(x.x(), x.y()) - ref;
    }
    if (k != 2) continue;
    const Eigen::Vector3d n = (*p[1] - *p[0]).cross(*p[2] - *p[0]);
    const Eigen::Vector2d d(-n.y(), n.x());
    if ((ends[1] - ends[0]).dot(d) < 0) std::swap(ends[0], ends[1]);
    const double w = ends[0].x() * ends[1].y() - ends[1].x() * ends[0].y();
    a2 += w;
    c6 += w * (ends[0] + ends[1]);
    pts.push_back(ends[0] + ref);
    pts.push_back(ends[1] + ref);
  }
  if (!(a2 > 1e-12)) return false;
  std::vector<Eigen::Vector2d> hull = convexHull(pts);
  double hull_area = 0.0;
  polygonCentroid(hull, &hull_area);
  if (hull.size() < 3 || !(hull_area > 1e-9)) return false;
  region->ground_z = zmin;
  region->hull = std::move(hull);
  region->area_mm2 = hull_area;
  region->centroid = ref + c6 / (3.0 * a2);
  return true;
}

}  // namespace sfcarve
