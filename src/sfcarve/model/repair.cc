#include "sfcarve/model/repair.h"

#include <openvdb/tools/MeshToVolume.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "sfcarve/core/error.h"
#include "sfcarve/core/run_context.h"
#include "sfcarve/core/union_find.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/geometry/mesh_cleanup.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/model/detail/repair_cgal.h"
#include "sfcarve/model/shell.h"

namespace sfcarve {

// The messages name the fields without the struct: the CLI has no flag for them (its --voxel
// sets the shell's voxel, which prepare passes on), so they reach library callers only.
bool RepairOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(voxel_mm >= 0) || !std::isfinite(voxel_mm))
    return fail("repair options: voxel_mm must be >= 0 mm (0 = automatic)");
  if (!(self_intersection_volume_tol >= 0 && self_intersection_volume_tol < 1))
    return fail("repair options: self_intersection_volume_tol must be in [0, 1)");
  if (!(max_dropped_area_fraction >= 0 && max_dropped_area_fraction < 1))
    return fail("repair options: max_dropped_area_fraction must be in [0, 1)");
  if (max_cubic_hole_edges < 3) return fail("repair options: max_cubic_hole_edges must be >= 3");
  return true;
}

namespace {

struct Part {
  TriMesh mesh;
  double volume = 0.0;  // signed, divergence theorem
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  bool void_shell = false;       // inward facing, inside another part
  bool self_intersects = false;  // and keeps its triangles
  bool from_level_set = false;
};

// The triangles `ids` of `m` as a mesh of their own (vertices in order of first use).
TriMesh subMesh(const TriMesh& m, const std::vector<int32_t>& ids) {
  TriMesh out;
  TriangleList tris;
  tris.reserve(ids.size());
  for (const int32_t i : ids) tris.push_back(m.triangles[size_t(i)]);
  const std::vector<int32_t> old = compactPoints(&tris, m.vertices.size());
  out.vertices.reserve(old.size());
  for (const int32_t i : old) out.vertices.push_back(m.vertices[size_t(i)]);
  out.triangles = std::move(tris);
  return out;
}

void flip(TriMesh* m) {
  for (auto& t : m->triangles) std::swap(t[1], t[2]);
}

bool boxesOverlap(const Part& a, const Part& b) {
  return (a.lo.array() <= b.hi.array()).all() && (b.lo.array() <= a.hi.array()).all();
}

bool boxInside(const Part& in, const Part& out) {
  return (out.lo.array() <= in.lo.array()).all() && (in.hi.array() <= out.hi.array()).all();
}

std::string mm(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

}  // namespace

namespace {

// The zero surface of the level set (meshToVolume: its flood fill makes it the union) of the
// given meshes, outward oriented, not decimated.
TriMesh levelSetSurface(const std::vector<const TriMesh*>& parts, double voxel_mm,
                        const RunContext& run) {
  openvdb::initialize();
  auto xform = openvdb::math::Transform::createLinearTransform(voxel_mm);
  std::vector<openvdb::Vec3s> pts;
  std::vector<openvdb::Vec3I> tris;
  for (const TriMesh* p : parts) {
    const uint32_t base = uint32_t(pts.size());
    for (const auto& v : p->vertices)
      pts.push_back(xform->worldToIndex(openvdb::Vec3d(v.x(), v.y(), v.z())));
    for (const auto& t : p->triangles)
      tris.emplace_back(base + uint32_t(t[0]), base + uint32_t(t[1]), base + uint32_t(t[2]));
  }
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(pts, tris);
  const auto grid = openvdb::tools::meshToVolume<openvdb::FloatGrid>(adapter, *xform, 3.0f, 3.0f);
  run.throwIfCancelled();
  return levelSetToMesh(*grid, 0.0);
}

// A level-set surface made manifold and decimated within max_distance_mm.
TriMesh decimateLevelSet(const TriMesh& surface, double max_distance_mm) {
  // volumeToMesh may leave a non-manifold vertex where the zero surface touches itself: the
  // soup step splits it, so the decimation sees a 2-manifold.
  TriMesh manifold = detail::orientSoup(surface).mesh;
  const MeshTopology t = analyzeTopology(manifold);
  if (!t.closed() || !t.oriented()) return surface;  // not decimated
  TriMesh out = detail::decimateWithin(manifold, max_distance_mm);
  if (meshMoments(out).v < 0) flip(&out);
  return out;
}

}  // namespace

TriMesh levelSetUnion(const std::vector<const TriMesh*>& parts, double voxel_mm,
                      double max_distance_mm, const RunContext& run) {
  return decimateLevelSet(levelSetSurface(parts, voxel_mm, run), max_distance_mm);
}

namespace {

RepairResult repairPass(const TriMesh& input, const RepairOptions& o, const RunContext& run) {
  RepairResult r;
  r.input_triangles = input.triangles.size();
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  if (!input.bounds(&lo, &hi)) throwError(ErrorCode::kBadInput, "mesh has no vertices");
  r.voxel_mm = o.voxel_mm > 0 ? o.voxel_mm : autoVoxelSize(hi - lo, 0.0);
  const double voxel = r.voxel_mm;
  const MeshTopology topo = analyzeTopology(input);
  const bool sound_topology = topo.closed() && topo.oriented();

  // 1. The soup: fins and duplicates out, orientation made consistent per piece.
  TriMesh work;
  if (sound_topology) {
    work = input;
  } else {
    TriMesh fins = input;
    fins.triangles = dropDegenerateAndCancelling(input.triangles);
    r.cancelled_triangles = input.triangles.size() - fins.triangles.size();
    const detail::OrientedSoup os = detail::orientSoup(fins);
    r.duplicate_triangles = os.duplicate_polygons;
    r.reoriented = topo.misoriented_edges > 0;
    work = os.mesh;
    if (r.cancelled_triangles)
      r.warnings.push_back(std::to_string(r.cancelled_triangles / 2) +
                           " zero-thickness fins (triangle pairs on the same points) removed");
    if (r.duplicate_triangles)
      r.warnings.push_back(std::to_string(r.duplicate_triangles) +
                           " duplicate or degenerate triangles removed");
    if (topo.misoriented_edges)
      r.warnings.push_back("orientation made consistent (" +
                           std::to_string(topo.misoriented_edges) + " misoriented edges)");
    if (topo.nonmanifold_edges)
      r.warnings.push_back(std::to_string(topo.nonmanifold_edges) +
                           " non-manifold edges split into manifold pieces");
  }
  run.throwIfCancelled();

  // 2. Pieces: holes closed, zero-volume sheets dropped.
  const MeshTopology wt = sound_topology ? topo : analyzeTopology(work);
  const double total_area = work.area();
  std::vector<Part> parts;
  size_t open_edges = 0, open_holes = 0;
  double open_extent = 0.0;
  size_t dropped_open = 0;
  for (const ShellInfo& s : wt.shells) {
    Part p;
    p.mesh = sound_topology && wt.shells.size() == 1 ? work : subMesh(work, s.triangles);
    if (!sound_topology) {
      const MeshTopology pt = analyzeTopology(p.mesh);
      if (pt.boundary_edges > 0) {
        const std::vector<detail::HoleFill> holes =
            detail::fillHoles(&p.mesh, o.max_cubic_hole_edges);
        size_t failed_edges = 0, failed = 0;
        double failed_extent = 0;
        for (const auto& h : holes) {
          if (h.filled) {
            ++r.holes_filled;
            r.hole_edges += h.edges;
          } else {
            ++failed;
            failed_edges += h.edges;
            failed_extent = std::max(failed_extent, h.extent_mm);
          }
        }
        p.mesh = weldVertices(p.mesh);  // the copies of split points, see fillHoles
        p.mesh.triangles = dropDegenerateAndCancelling(p.mesh.triangles);
        // Still open: a loop CGAL could not close. (Edges the weld made non-manifold are
        // left to the next pass, repairMesh.)
        const size_t left = analyzeTopology(p.mesh).boundary_edges;
        if (failed > 0 || left > 0) {
          if (p.mesh.area() <= o.max_dropped_area_fraction * total_area) {
            ++dropped_open;
            ++r.dropped_pieces;
            continue;
          }
          open_edges += std::max(failed_edges, left);
          open_holes += std::max<size_t>(failed, 1);
          open_extent = std::max(open_extent, failed_extent);
          continue;
        }
      }
    }
    p.volume = meshMoments(p.mesh).v;
    p.mesh.bounds(&p.lo, &p.hi);
    // A sheet: thinner on average than a hundredth of a voxel (fins, doubled patches).
    const double a = p.mesh.area();
    if (!(std::abs(p.volume) > 0.01 * voxel * a)) {
      ++r.dropped_pieces;
      continue;
    }
    parts.push_back(std::move(p));
  }
  if (r.holes_filled)
    r.warnings.push_back(std::to_string(r.holes_filled) + " holes closed (" +
                         std::to_string(r.hole_edges) + " boundary edges)");
  if (r.dropped_pieces)
    r.warnings.push_back(std::to_string(r.dropped_pieces) +
                         " pieces that enclose no volume removed (sheets, fins, stray faces" +
                         (dropped_open ? ", small open pieces" : "") + ")");
  if (open_holes > 0) {
    throwError(ErrorCode::kBadInput,
               "mesh is open: " + std::to_string(open_edges) + " boundary edges in " +
                   std::to_string(open_holes) + (open_holes == 1 ? " hole" : " holes") +
                   ", the largest " + mm(open_extent) + " mm across: cannot be closed");
  }
  if (parts.empty())
    throwError(ErrorCode::kBadInput,
               "mesh encloses no volume: its " + std::to_string(wt.shells.size()) +
                   (wt.shells.size() == 1 ? " piece is a sheet" : " pieces are sheets") +
                   " (open or of zero thickness) that bound nothing");
  run.throwIfCancelled();

  // 3. Orientation of closed shells (voids kept), shells that intersect themselves.
  std::vector<size_t> positive;
  for (size_t i = 0; i < parts.size(); ++i)
    if (parts[i].volume > 0) positive.push_back(i);
  for (auto& p : parts) {
    if (p.volume >= 0) continue;
    bool inside = false;
    for (const size_t j : positive)
      if (boxInside(p, parts[j]) && detail::insideClosed(parts[j].mesh, p.mesh.vertices[0])) {
        inside = true;
        break;
      }
    if (inside) {
      p.void_shell = true;
    } else {
      flip(&p.mesh);
      p.volume = -p.volume;
      ++r.flipped_shells;
    }
  }
  if (r.flipped_shells)
    r.warnings.push_back(std::to_string(r.flipped_shells) + " inside-out shells turned outward");
  for (auto& p : parts) {
    if (!detail::selfIntersects(p.mesh)) continue;
    TriMesh ls = levelSetSurface({&p.mesh}, voxel, run);
    const double v_ls = std::abs(meshMoments(ls).v);
    if (std::abs(std::abs(p.volume) - v_ls) <= o.self_intersection_volume_tol * v_ls) {
      p.self_intersects = true;
      ++r.self_intersecting_kept;
      r.warnings.push_back("a shell intersects itself locally (volume " + mm(std::abs(p.volume)) +
                           " mm^3 by its faces, " + mm(v_ls) +
                           " mm^3 enclosed): its own triangles are kept");
      continue;
    }
    r.warnings.push_back("a shell intersects itself (volume " + mm(std::abs(p.volume)) +
                         " mm^3 by its faces, " + mm(v_ls) +
                         " mm^3 enclosed): rebuilt from the level set (voxel " + mm(voxel) +
                         " mm)");
    p.mesh = decimateLevelSet(ls, 0.25 * voxel);
    p.volume = meshMoments(p.mesh).v;
    p.mesh.bounds(&p.lo, &p.hi);
    p.from_level_set = true;
    p.void_shell = false;
    ++r.level_set_parts;
  }
  run.throwIfCancelled();

  // 4. Overlapping outward shells -> their union.
  UnionFind groups(parts.size());
  bool overlaps = false;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].void_shell) continue;
    for (size_t j = i + 1; j < parts.size(); ++j) {
      if (parts[j].void_shell || !boxesOverlap(parts[i], parts[j])) continue;
      if (detail::meshesOverlap(parts[i].mesh, parts[j].mesh)) {
        groups.unite(int32_t(i), int32_t(j));
        overlaps = true;
      }
    }
  }
  std::vector<Part> merged;
  if (!overlaps) {
    merged = std::move(parts);
  } else {
    std::vector<std::vector<size_t>> members(parts.size());
    for (size_t i = 0; i < parts.size(); ++i) members[size_t(groups.find(int32_t(i)))].push_back(i);
    for (size_t g = 0; g < parts.size(); ++g) {
      const auto& ids = members[g];
      if (ids.empty()) continue;
      if (ids.size() == 1) {
        merged.push_back(std::move(parts[ids[0]]));
        continue;
      }
      Part u;
      bool ok = std::none_of(ids.begin(), ids.end(),
                             [&](size_t i) { return parts[i].self_intersects; });
      if (ok) {
        u.mesh = parts[ids[0]].mesh;
        for (size_t k = 1; k < ids.size() && ok; ++k) {
          TriMesh next;
          ok = detail::unionOf(u.mesh, parts[ids[k]].mesh, &next);
          if (ok) u.mesh = std::move(next);
        }
        if (ok) {
          const MeshTopology ut = analyzeTopology(u.mesh);
          ok = ut.closed() && ut.oriented() && !detail::selfIntersects(u.mesh);
        }
      }
      if (ok) {
        r.unions += ids.size() - 1;
      } else {
        std::vector<const TriMesh*> src;
        for (const size_t i : ids) src.push_back(&parts[i].mesh);
        u.mesh = levelSetUnion(src, voxel, 0.25 * voxel, run);
        u.from_level_set = true;
        ++r.level_set_parts;
        r.warnings.push_back(std::to_string(ids.size()) +
                             " overlapping shells united through the level set (voxel " +
                             mm(voxel) + " mm)");
      }
      u.volume = meshMoments(u.mesh).v;
      merged.push_back(std::move(u));
    }
    if (r.unions)
      r.warnings.push_back(std::to_string(r.unions + 1) +
                           " overlapping shells replaced by their union (what a slicer prints)");
  }

  r.changed = !sound_topology || r.flipped_shells > 0 || r.level_set_parts > 0 || overlaps ||
              r.dropped_pieces > 0;
  if (!r.changed) {
    r.mesh = input;
  } else {
    for (const auto& p : merged) {
      r.mesh.append(p.mesh);
      if (p.from_level_set) r.level_set_triangles += p.mesh.triangles.size();
    }
  }
  return r;
}

void add(RepairResult* r, const RepairResult& n) {
  r->cancelled_triangles += n.cancelled_triangles;
  r->duplicate_triangles += n.duplicate_triangles;
  r->reoriented = r->reoriented || n.reoriented;
  r->flipped_shells += n.flipped_shells;
  r->holes_filled += n.holes_filled;
  r->hole_edges += n.hole_edges;
  r->dropped_pieces += n.dropped_pieces;
  r->unions += n.unions;
  r->level_set_parts += n.level_set_parts;
  r->level_set_triangles = n.level_set_parts ? n.level_set_triangles : r->level_set_triangles;
  r->self_intersecting_kept = std::max(r->self_intersecting_kept, n.self_intersecting_kept);
  for (const auto& w : n.warnings) r->warnings.push_back(w);
}

}  // namespace

RepairResult repairMesh(const TriMesh& input, const RepairOptions& o, const RunContext& run) {
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  const auto t0 = std::chrono::steady_clock::now();
  // CGAL reports what it cannot do by exceptions; those that escape the conservative answers
  // of repair_cgal.cc are an input this stage cannot repair (exit 2), not an internal error.
  const auto once = [&](const TriMesh& m) {
    try {
      return repairPass(m, o, run);
    } catch (const Error&) {
      throw;  // ours, a cancel included
    } catch (const std::exception& e) {
      std::string what = e.what();
      std::replace(what.begin(), what.end(), '\n', ' ');
      throwError(ErrorCode::kBadInput, "mesh cannot be repaired (CGAL: " + what + ")");
    }
  };
  RepairResult r = once(input);
  // orient_polygon_soup gives each piece meeting at a non-manifold point a copy of the point;
  // where hole patches end on the same points again, the surface touches itself once the
  // copies are welded, as every reader of the written file welds them. The welded mesh goes
  // through another pass where that leaves it open or non-manifold (at most three passes),
  // then the level set is the last resort.
  for (int pass = 1; r.changed; ++pass) {
    TriMesh welded = weldVertices(r.mesh);
    // A hole patch may end up on the points of an existing triangle, facing the other way (a
    // zero-thickness pair once welded): both go.
    const size_t before = welded.triangles.size();
    welded.triangles = dropDegenerateAndCancelling(welded.triangles);
    r.cancelled_triangles += before - welded.triangles.size();
    const MeshTopology t = analyzeTopology(welded);
    if (t.closed() && t.oriented()) {
      r.mesh = std::move(welded);
      break;
    }
    if (pass == 3) {
      r.mesh = levelSetUnion({&welded}, r.voxel_mm, 0.25 * r.voxel_mm, run);
      r.level_set_parts = 1;
      r.level_set_triangles = r.mesh.triangles.size();
      r.warnings.push_back("the repaired pieces do not form a closed surface: the outer surface "
                           "is rebuilt from the level set (voxel " + mm(r.voxel_mm) + " mm)");
      break;
    }
    const RepairResult next = once(welded);
    r.mesh = next.mesh;
    add(&r, next);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sfcarve
