// Generates vdb_samples/ (docs/samples.md): small models in mm that do not stand (or spin)
// as solids, each as a closed, consistently oriented OBJ mesh and a level-set .vdb.
//
// Usage: gen_samples <output dir>
//
// Each model is an analytic signed distance function (SDF, world mm, +z up, ground z = 0):
// a union of primitives intersected with the half-space z >= 0 (the flat contact cut). The
// SDF is sampled on a grid, meshed with openvdb::tools::volumeToMesh, quads are split, the
// mesh is welded and checked; the .vdb holds meshToLevelSet of that mesh ("surface").
// Output is deterministic: serial sampling, fixed parameters, vertices rounded to 1e-4 mm,
// and the random file UUID that OpenVDB writes is replaced by a hash of the file's content.
#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "sfcarve/geometry/body.h"
#include "sfcarve/geometry/hydrostatics.h"
#include "sfcarve/core/error.h"
#include "sfcarve/io/mesh_io.h"
#include "sfcarve/goals/spin_figures.h"
#include "sfcarve/geometry/topology.h"
#include "sample_shapes.h"

namespace {

using namespace samples;  // NOLINT: the shapes and their description

constexpr double kMeshVoxelMm = 0.6;   // SDF sampling for the mesh extraction
constexpr double kAdaptivity = 0.005;  // volumeToMesh adaptivity (fewer triangles, closed)
constexpr double kVdbVoxelMm = 0.5;    // voxel size of the shipped level sets
constexpr float kVdbHalfWidth = 3.0f;  // narrow band half width, voxels
constexpr double kCheckVoxelMm = 0.4;  // voxel sum of the carving-feasibility check
constexpr double kErodeMm = 1.5;       // wall kept by the check
constexpr double kContactEpsMm = 0.1;  // contact band (ContactOptions default)

// ---- the models ------------------------------------------------------------------------------

// (a) A leaning capsule: radius 12 mm, 45 mm between the cap centres (69 mm long), tilted
// 35 deg from vertical towards +x; its lower cap is cut flat 9 mm above its lowest point.
Sample tower() {
  const double r = 12.0, len = 45.0, tilt = deg(35.0), cut = 9.0;
  const Vector3d dir(std::sin(tilt), 0.0, std::cos(tilt));
  const Vector3d a(0.0, 0.0, r - cut);  // lower cap centre; the lowest point is at z = -cut
  const Vector3d b = a + len * dir;
  Sample s;
  s.name = "tower";
  s.what =
      "leaning capsule r 12 mm, 45 mm between cap centres, tilted 35 deg towards +x, "
      "cut flat 9 mm above its lowest point";
  s.stand = true;
  s.sdf = [=](const Vector3d& p) { return aboveGround(capsule(p, a, b, r), p); };
  s.lo = Vector3d(-r, -r, 0.0);
  s.hi = Vector3d(b.x() + r, r, b.z() + r);
  return s;
}

// (b) Two fused spheres: r 20 mm and r 13 mm, centres 30 mm apart, the small one 20 deg above
// the horizontal beside the big one; cut flat 0.4 mm above the big sphere's lowest point.
Sample spheres() {
  const double r1 = 20.0, r2 = 13.0, dist = 30.0, elev = deg(20.0), cut = 0.4;
  const Vector3d c1(0.0, 0.0, r1 - cut);
  const Vector3d c2 = c1 + dist * Vector3d(std::cos(elev), 0.0, std::sin(elev));
  Sample s;
  s.name = "spheres";
  s.what =
      "fused spheres r 20 and 13 mm, centres 30 mm apart, the small one 20 deg above "
      "horizontal towards +x, cut flat 0.4 mm above the lowest point";
  s.stand = true;
  s.sdf = [=](const Vector3d& p) {
    return aboveGround(std::min(sphere(p, c1, r1), sphere(p, c2, r2)), p);
  };
  s.lo = Vector3d(-r1, -r1, 0.0);
  s.hi = Vector3d(c2.x() + r2, r1, std::max(c1.z() + r1, c2.z() + r2));
  return s;
}

// (c) A tilted ellipsoid for spinning: semi-axes 30, 22, 16 mm, rotated 20 deg about x and
// 8 deg about y, with a tiny flat 0.15 mm above its lowest point (the spin contact).
Sample ellipsoidSample() {
  const Vector3d axes(30.0, 22.0, 16.0);
  const double cut = 0.15;
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(deg(8.0), Vector3d::UnitY()) *
                               Eigen::AngleAxisd(deg(20.0), Vector3d::UnitX()))
                                  .toRotationMatrix();
  // Support point in -z of {c + rot diag(axes) u : |u| = 1}: c - M e_z / sqrt(e_z' M e_z) with
  // M = rot diag(axes^2) rot'. Put it at (0, 0, -cut).
  const Eigen::Matrix3d m = rot * axes.cwiseProduct(axes).asDiagonal() * rot.transpose();
  const Vector3d mz = m.col(2);
  const Vector3d low = -mz / std::sqrt(mz.z());
  const Vector3d c = Vector3d(0.0, 0.0, -cut) - low;
  Sample s;
  s.name = "ellipsoid";
  s.what =
      "ellipsoid semi-axes 30, 22, 16 mm, rotated 20 deg about x and 8 deg about y, "
      "flat cut 0.15 mm above the lowest point";
  s.stand = false;
  s.sdf = [=](const Vector3d& p) { return aboveGround(ellipsoid(p, c, rot, axes), p); };
  // Bounding box of the ellipsoid: half extents sqrt(diag(M)).
  const Vector3d half(std::sqrt(m(0, 0)), std::sqrt(m(1, 1)), std::sqrt(m(2, 2)));
  s.lo = (c - half).cwiseMax(Vector3d(-1e9, -1e9, 0.0));
  s.hi = c + half;
  return s;
}

// The profile of the tops' body, (r, z) in mm: a cone from a flat tip of radius ~0.9 mm (the
// cone continues to z = -0.6, below the ground cut) to radius 24 mm at z = 13, a rim up to
// z = 19, a shoulder to r 8 at z = 23 and a stem r 3 up to z = 33.
std::vector<Vector2d> topProfile() {
  return {{0.0, -0.6}, {24.0, 13.0}, {24.0, 19.0}, {8.0, 23.0}, {3.0, 23.0}, {3.0, 33.0}, {0.0, 33.0}};
}

// (d) A top with an off-axis bump: the body of revolution of topProfile() about the z axis
// through the tip, plus a sphere r 6.5 mm centred at (14, 0, 22) on the shoulder.
Sample topBump() {
  const std::vector<Vector2d> prof = topProfile();
  const Vector3d bump(14.0, 0.0, 22.0);
  const double rb = 6.5;
  Sample s;
  s.name = "top_bump";
  s.what =
      "top: cone (flat tip r ~0.9 mm) to r 24 mm at z 13, rim to z 19, shoulder to r 8 at z 23, "
      "stem r 3 to z 33; plus a sphere r 6.5 mm at (14, 0, 22)";
  s.stand = false;
  s.kind = Kind::kSpin;
  s.strict_spin = true;
  s.sdf = [=](const Vector3d& p) {
    return aboveGround(std::min(revolved(prof, p), sphere(p, bump, rb)), p);
  };
  s.lo = Vector3d(-24.0, -24.0, 0.0);
  s.hi = Vector3d(24.0, 24.0, 33.0);
  return s;
}

// (e) A top whose upper part is tilted and offset: the cone of topProfile() up to z = 13 about
// the z axis through the tip, and the rest (rim, shoulder, stem) tilted 5 deg about y (pivot on
// the axis at z = 13) and shifted 1.5 mm towards +x.
Sample topTilted() {
  const std::vector<Vector2d> low = {{0.0, -0.6}, {24.0, 13.0}, {0.0, 13.0}};
  const std::vector<Vector2d> up = {{0.0, 12.0}, {24.0, 12.0}, {24.0, 19.0}, {8.0, 23.0},
                                    {3.0, 23.0}, {3.0, 33.0}, {0.0, 33.0}};
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(deg(5.0), Vector3d::UnitY()).toRotationMatrix();
  const Vector3d pivot(1.5, 0.0, 13.0);
  Sample s;
  s.name = "top_tilted";
  s.what =
      "top: the cone of top_bump up to z 13, the rim, shoulder and stem above it tilted 5 deg "
      "about y (pivot at z 13) and shifted 1.5 mm towards +x";
  s.stand = false;
  s.kind = Kind::kSpin;
  s.strict_spin = true;
  s.sdf = [=](const Vector3d& p) {
    const Vector3d q = rot.transpose() * (p - pivot) + Vector3d(0.0, 0.0, 13.0);
    return aboveGround(std::min(revolved(low, p), revolved(up, q)), p);
  };
  s.lo = Vector3d(-25.0, -25.0, 0.0);
  s.hi = Vector3d(28.0, 25.0, 34.0);
  return s;
}

// (f) An asymmetric yo-yo spinning about x: disc A r 24 mm, x in [-11, -4], centred on the
// axle (y 0, z 24); disc B r 21 mm, x in [4, 11], its centre 1.3 mm above and 0.5 mm beside
// the axle (y 0.5, z 25.3); axle r 5 mm between them; rounded rims (r 1.5 mm); everything
// lowered 0.2 mm and cut flat at z = 0. Disc A alone sets the y and z extent, so the centre of
// the bounding box (the default yo-yo spin point) is 0.1 mm above the axle (the flat cut).
Sample yoyo() {
  const double ra = 24.0, rb = 21.0, axle_z = 24.0, round = 1.5;
  const Vector3d cb(0.0, 0.5, 25.3);
  // A disc about x: x in [x0, x1], radius r, centre (y, z) c, edges rounded by `round`.
  auto disc = [round](const Vector3d& p, double x0, double x1, double r, const Vector3d& c) {
    const Vector2d q(std::hypot(p.y() - c.y(), p.z() - c.z()), p.x() - 0.5 * (x0 + x1));
    const Vector2d half(r - round, 0.5 * (x1 - x0) - round);
    const Vector2d d(q.x() - half.x(), std::abs(q.y()) - half.y());
    return Vector2d(std::max(d.x(), 0.0), std::max(d.y(), 0.0)).norm() +
           std::min(std::max(d.x(), d.y()), 0.0) - round;
  };
  const double cut = 0.2;
  Sample s;
  s.name = "yoyo";
  s.what =
      "yo-yo about x: disc r 24 mm (x -11..-4) on the axle y 0, z 23.8; disc r 21 mm "
      "(x 4..11) 1.3 mm above and 0.5 mm beside the axle; axle r 5; rims rounded 1.5 mm; "
      "flat cut 0.2 mm";
  s.stand = false;
  s.kind = Kind::kYoyo;
  s.strict_spin = true;
  const Vector3d ca(0.0, 0.0, axle_z - cut), cbb = cb - Vector3d(0.0, 0.0, cut);
  s.sdf = [=](const Vector3d& p) {
    const double a = disc(p, -11.0, -4.0, ra, ca);
    const double b = disc(p, 4.0, 11.0, rb, cbb);
    const double axle = disc(p, -5.0, 5.0, 5.0, ca);
    return aboveGround(std::min({a, b, axle}), p);
  };
  s.lo = Vector3d(-11.0, -24.0, 0.0);
  s.hi = Vector3d(11.0, 24.0, 48.0);
  return s;
}

// (d) A scan-like leaning capsule: radius 10 mm, 35 mm between the cap centres, tilted 30 deg
// towards +x, whose underside is not flat but a slightly curved, uneven surface (a paraboloid
// 0.02 mm^-1 r^2 with a 0.05 mm ripple) about 7 mm above the lower cap's lowest point: its
// contact band at 0.1 mm is a patch of about 2 mm radius, too small to stand on even after
// carving, until the base is cut flat. A few triangles are removed afterwards (holes).
Sample scan() {
  const double r = 10.0, len = 35.0, tilt = deg(30.0), cut = 7.0, k = 0.02, ripple = 0.05;
  const Vector3d dir(std::sin(tilt), 0.0, std::cos(tilt));
  const Vector3d a(0.0, 0.0, r - cut);
  const Vector3d b = a + len * dir;
  Sample s;
  s.name = "scan";
  s.what =
      "scan-like leaning capsule r 10 mm, 35 mm between cap centres, tilted 30 deg towards +x, "
      "curved uneven underside (0.02 r^2 + 0.05 mm ripple), 3 triangles missing";
  s.stand = true;
  s.sdf = [=](const Vector3d& p) {
    const double under =
        k * (p.x() * p.x() + p.y() * p.y()) +
        ripple * std::sin(0.5 * p.x() + 0.3) * std::cos(0.4 * p.y()) - ripple * std::sin(0.3);
    return std::max(capsule(p, a, b, r), under - p.z());
  };
  s.lo = Vector3d(-r, -r, -ripple - 0.1);
  s.hi = Vector3d(b.x() + r, r, b.z() + r);
  return s;
}

// Removes the triangle nearest to each point (by centroid): holes of a scan.
sfcarve::TriMesh punchHoles(const sfcarve::TriMesh& m, const std::vector<Vector3d>& at) {
  std::vector<char> drop(m.triangles.size(), 0);
  for (const Vector3d& q : at) {
    size_t best = 0;
    double bd = 1e300;
    for (size_t i = 0; i < m.triangles.size(); ++i) {
      const auto& t = m.triangles[i];
      const Vector3d c = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
      if ((c - q).squaredNorm() < bd) {
        bd = (c - q).squaredNorm();
        best = i;
      }
    }
    drop[best] = 1;
  }
  sfcarve::TriMesh out;
  out.vertices = m.vertices;
  for (size_t i = 0; i < m.triangles.size(); ++i)
    if (!drop[i]) out.triangles.push_back(m.triangles[i]);
  return out;
}

// ---- meshing ---------------------------------------------------------------------------------

// Samples the SDF on a grid of voxel size h (world = (ijk + 1/2) h, so no sample lies on the
// ground plane), narrow band of 3 voxels active, the rest inactive with +-background.
openvdb::FloatGrid::Ptr sampleSdf(const Sample& s, double h) {
  const float bg = static_cast<float>(3.0 * h);
  auto grid = openvdb::FloatGrid::create(bg);
  auto xform = openvdb::math::Transform::createLinearTransform(h);
  xform->postTranslate(openvdb::Vec3d(0.5 * h, 0.5 * h, 0.5 * h));
  grid->setTransform(xform);
  grid->setGridClass(openvdb::GRID_LEVEL_SET);
  auto acc = grid->getAccessor();
  const int pad = 4;
  const openvdb::Coord lo(static_cast<int>(std::floor(s.lo.x() / h)) - pad,
                          static_cast<int>(std::floor(s.lo.y() / h)) - pad,
                          static_cast<int>(std::floor(s.lo.z() / h)) - pad);
  const openvdb::Coord hi(static_cast<int>(std::ceil(s.hi.x() / h)) + pad,
                          static_cast<int>(std::ceil(s.hi.y() / h)) + pad,
                          static_cast<int>(std::ceil(s.hi.z() / h)) + pad);
  for (int i = lo.x(); i <= hi.x(); ++i) {
    for (int j = lo.y(); j <= hi.y(); ++j) {
      for (int k = lo.z(); k <= hi.z(); ++k) {
        const Vector3d p((i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h);
        const double d = s.sdf(p);
        if (std::abs(d) < bg) {
          acc.setValueOn(openvdb::Coord(i, j, k), static_cast<float>(d));
        } else if (d < 0) {
          acc.setValueOff(openvdb::Coord(i, j, k), -bg);
        }
      }
    }
  }
  return grid;
}

sfcarve::TriMesh extractMesh(const openvdb::FloatGrid& grid) {
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, points, tris, quads, 0.0, kAdaptivity);
  sfcarve::TriMesh m;
  m.vertices.reserve(points.size());
  for (const auto& p : points) {
    // Rounded to 1e-4 mm: shorter, platform-independent text.
    auto r = [](float x) { return std::round(double(x) * 1e4) / 1e4; };
    m.vertices.emplace_back(r(p.x()), r(p.y()), r(p.z()));
  }
  for (const auto& t : tris) {
    m.triangles.push_back(
        {static_cast<int32_t>(t[0]), static_cast<int32_t>(t[1]), static_cast<int32_t>(t[2])});
  }
  for (const auto& q : quads) {
    const int32_t a = q[0], b = q[1], c = q[2], d = q[3];
    // Split along the shorter diagonal.
    if ((m.vertices[a] - m.vertices[c]).squaredNorm() <=
        (m.vertices[b] - m.vertices[d]).squaredNorm()) {
      m.triangles.push_back({a, b, c});
      m.triangles.push_back({a, c, d});
    } else {
      m.triangles.push_back({a, b, d});
      m.triangles.push_back({b, c, d});
    }
  }
  m = sfcarve::weldVertices(m);
  // Drop zero-area triangles (repeated positions after rounding are removed by the weld).
  sfcarve::TriMesh out;
  out.vertices = m.vertices;
  for (const auto& t : m.triangles) {
    const Vector3d n =
        (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
    if (n.norm() > 1e-10) out.triangles.push_back(t);
  }
  // volumeToMesh's winding: make the outward orientation positive.
  if (sfcarve::meshMoments(out).v < 0) {
    for (auto& t : out.triangles) std::swap(t[1], t[2]);
  }
  return out;
}

// ---- writing ---------------------------------------------------------------------------------

// OpenVDB writes a random UUID (36 characters at byte 21 of the header); replace it by one
// derived from the rest of the file (FNV-1a), so the same grid gives the same bytes.
void writeVdb(const std::string& path, openvdb::FloatGrid::Ptr grid) {
  const std::string tmp = path + ".tmp";
  {
    openvdb::io::File file(tmp);
    openvdb::GridPtrVec grids{grid};
    file.write(grids);
    file.close();
  }
  std::string bytes;
  {
    std::ifstream f(tmp, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  constexpr size_t kAt = 21, kLen = 36;
  if (bytes.size() < kAt + kLen || bytes[kAt + 8] != '-') {
    throw sfcarve::Error(sfcarve::ErrorCode::kInternal, "unexpected .vdb header in " + tmp);
  }
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < bytes.size(); ++i) {
    if (i >= kAt && i < kAt + kLen) continue;
    h = (h ^ static_cast<unsigned char>(bytes[i])) * 1099511628211ull;
  }
  std::string uuid;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  const std::string hx = std::string(hex) + hex;  // 32 hex digits
  uuid = hx.substr(0, 8) + "-" + hx.substr(8, 4) + "-" + hx.substr(12, 4) + "-" + hx.substr(16, 4) +
         "-" + hx.substr(20, 12);
  bytes.replace(kAt, kLen, uuid);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!f) throw sfcarve::Error(sfcarve::ErrorCode::kIo, "cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

// ---- the carving-feasibility check ---------------------------------------------------------

struct Check {
  Vector3d com_fixed{0, 0, 0};
  double margin_fixed = 0.0;
  double removed_mm3 = 0.0;
};

// Removes all material deeper than kErodeMm whose xy lies on the far side of the contact
// centre g (direction u of the centre-of-mass offset), by a voxel sum of the SDF.
Check carveCheck(const Sample& s, const sfcarve::Moments& solid, const sfcarve::ContactRegion& c) {
  const double h = kCheckVoxelMm;
  const Vector2d g = c.centroid;
  const Vector2d u = (solid.centreOfMass().head<2>() - g).normalized();
  double n = 0.0;
  Vector3d sum(0, 0, 0);
  for (double x = std::floor(s.lo.x() / h) * h + 0.5 * h; x < s.hi.x(); x += h) {
    for (double y = std::floor(s.lo.y() / h) * h + 0.5 * h; y < s.hi.y(); y += h) {
      if ((Vector2d(x, y) - g).dot(u) <= 0) continue;
      for (double z = 0.5 * h; z < s.hi.z(); z += h) {
        const Vector3d p(x, y, z);
        if (s.sdf(p) < -kErodeMm) {
          n += 1.0;
          sum += p;
        }
      }
    }
  }
  Check out;
  const double dv = h * h * h;
  out.removed_mm3 = n * dv;
  out.com_fixed = (solid.p - sum * dv) / (solid.v - n * dv);
  out.margin_fixed = sfcarve::signedMargin(c.hull, out.com_fixed.head<2>());
  return out;
}

int run(const std::string& dir) {
  openvdb::initialize();
  std::filesystem::create_directories(dir);
  bool ok = true;
  std::printf(
      "voxel %.2f mm (mesh, adaptivity %.3f), %.2f mm (.vdb, half width %.0f), "
      "contact eps %.2f mm, check erosion %.1f mm\n",
      kMeshVoxelMm, kAdaptivity, kVdbVoxelMm, kVdbHalfWidth, kContactEpsMm, kErodeMm);
  std::vector<Sample> all = {tower(),     spheres(), ellipsoidSample(), topBump(),
                             topTilted(), yoyo(),    scan()};
  for (const Sample& f : floatSamples()) all.push_back(f);
  for (const Sample& s : all) {
    const bool is_float = s.kind == Kind::kFloat;
    const bool is_scan = s.name == "scan";
    sfcarve::TriMesh mesh = extractMesh(*sampleSdf(s, kMeshVoxelMm));
    if (is_scan) {
      const double top = s.hi.z() - 0.1;
      mesh = punchHoles(mesh, {Vector3d(s.hi.x() - 10.0, 0.0, top), Vector3d(10.0, 10.0, 20.0),
                               Vector3d(10.0, -10.0, 25.0)});
    }
    const sfcarve::MeshTopology topo = sfcarve::analyzeTopology(mesh);
    const sfcarve::Moments mom = sfcarve::meshMoments(mesh);
    const sfcarve::ContactRegion c = sfcarve::contactRegion(mesh, {kContactEpsMm});
    const Vector3d com = mom.centreOfMass();
    const double margin = sfcarve::signedMargin(c.hull, com.head<2>());
    std::printf("%s: %s\n", s.name.c_str(), s.what.c_str());
    std::printf("  triangles %zu, vertices %zu, shells %zu, closed %d, oriented %d\n",
                mesh.triangles.size(), mesh.vertices.size(), topo.shells.size(), topo.closed(),
                topo.oriented());
    std::printf("  volume %.1f mm^3, COM (%.2f, %.2f, %.2f) mm\n", mom.v, com.x(), com.y(),
                com.z());
    std::printf("  contact: centroid (%.2f, %.2f) mm, area %.1f mm^2, %zu hull points\n",
                c.centroid.x(), c.centroid.y(), c.area_mm2, c.hull.size());
    std::printf("  COM offset from contact centre %.2f mm, margin %.2f mm\n",
                (com.head<2>() - c.centroid).norm(), margin);
    bool good = topo.closed() && topo.oriented() && topo.shells.size() == 1 &&
                (s.strict_spin || !c.pointed());
    if (is_scan) {
      // Open (3 holes), and the solid falls on its contact patch.
      std::printf("  holes: %zu boundary edges\n", topo.boundary_edges);
      good = topo.boundary_edges == 9 && topo.oriented() && margin < -1.0;
    } else if (is_float) {
      // Solid PLA sinks in fresh water (carve --goal float carves it to float upright).
      const sfcarve::FloatFigures f =
          sfcarve::floatFigures(mesh, mom, sfcarve::FloatOptions{});
      std::printf("  float (PLA 1.24 g/cm^3 in water): %.2f g, envelope %.1f mm^3, %s\n",
                  f.mass_g, f.envelope_mm3, f.floats ? "floats" : "sinks");
      good = good && !f.floats;
    } else if (s.strict_spin) {
      // The spin goal (sfcarve carve --goal spin|yoyo, default tolerances) is missed solid.
      const int axis = s.kind == Kind::kYoyo ? 0 : 2;
      const Vector3d point = sfcarve::defaultSpinPoint(mesh, c, axis);
      const sfcarve::SpinFigures f = sfcarve::spinFigures(mom, point, axis);
      std::printf(
          "  spin about %s through (%.3f, %.3f, %.3f)%s: E_spin %.4f, com %.3f mm from the axis, "
          "largest principal axis %.2f deg from it, moments %.4g %.4g %.4g mm^5\n",
          sfcarve::spinAxisName(axis), point.x(), point.y(), point.z(),
          axis == 2 && c.pointed() ? " (pointed)" : "", f.e_spin, f.com_offset_mm,
          f.axis_angle_deg, f.principal_moments[0], f.principal_moments[1],
          f.principal_moments[2]);
      good = good && !sfcarve::checkSpinGoal(f, sfcarve::SpinTolerance{}).reached;
    } else if (s.stand) {
      const Check k = carveCheck(s, mom, c);
      std::printf(
          "  check: removing %.0f mm^3 (interior eroded %.1f mm, far side) moves the COM "
          "to (%.2f, %.2f): margin %.2f mm\n",
          k.removed_mm3, kErodeMm, k.com_fixed.x(), k.com_fixed.y(), k.margin_fixed);
      good = good && margin < -1.0 && k.margin_fixed > 1.0;
    } else {
      const Eigen::Matrix3d inertia = mom.inertia();
      const auto pr = sfcarve::principal(inertia);
      const double tilt = std::acos(std::min(1.0, std::abs(pr.axes.col(2).z()))) * 180.0 / kPi;
      const double espin = (inertia(0, 0) * inertia(0, 0) + inertia(1, 1) * inertia(1, 1) +
                            2 * inertia(0, 1) * inertia(0, 1)) /
                           (inertia(2, 2) * inertia(2, 2));
      const double eaxis = (inertia(0, 2) * inertia(0, 2) + inertia(1, 2) * inertia(1, 2)) /
                           (inertia(2, 2) * inertia(2, 2));
      const double ecom = (com.head<2>() - c.centroid).squaredNorm();
      std::printf(
          "  principal moments %.4g %.4g %.4g mm^5 (about the COM), the axis of the "
          "largest tilted %.1f deg from z\n",
          pr.moments[0], pr.moments[1], pr.moments[2], tilt);
      std::printf(
          "  spin energies (docs/method.md 6, spin point = contact centre): E_spin %.3f, "
          "E_axis %.4f, E_com %.2f mm^2\n",
          espin, eaxis, ecom);
    }
    if (!good) {
      std::printf("  FAILED: the sample does not keep its promise\n");
      ok = false;
    }
    sfcarve::writeMesh(dir + "/" + s.name + ".obj", mesh, sfcarve::MeshFormat::kObj);
    if (s.strict_spin || is_scan || is_float) {  // spin, float and scan: meshes only
      std::printf("  wrote %s.obj (%ju bytes)\n", s.name.c_str(),
                  static_cast<uintmax_t>(std::filesystem::file_size(dir + "/" + s.name + ".obj")));
      continue;
    }
    std::vector<openvdb::Vec3s> pts;
    std::vector<openvdb::Vec3I> tris;
    for (const auto& v : mesh.vertices) pts.emplace_back(v.x(), v.y(), v.z());
    for (const auto& t : mesh.triangles) tris.emplace_back(t[0], t[1], t[2]);
    auto ls = openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(
        *openvdb::math::Transform::createLinearTransform(kVdbVoxelMm), pts, tris, kVdbHalfWidth);
    ls->setName("surface");
    ls->setGridClass(openvdb::GRID_LEVEL_SET);
    writeVdb(dir + "/" + s.name + ".vdb", ls);
    std::printf("  wrote %s.obj (%ju bytes), %s.vdb (%ju bytes, %ju active voxels)\n",
                s.name.c_str(),
                static_cast<uintmax_t>(std::filesystem::file_size(dir + "/" + s.name + ".obj")),
                s.name.c_str(),
                static_cast<uintmax_t>(std::filesystem::file_size(dir + "/" + s.name + ".vdb")),
                static_cast<uintmax_t>(ls->activeVoxelCount()));
  }
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: gen_samples <output dir>\n");
    return 2;
  }
  try {
    return run(argv[1]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gen_samples: %s\n", e.what());
    return 4;
  }
}
