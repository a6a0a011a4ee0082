#include "sfcarve/model/prepare.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "sfcarve/geometry/topology.h"
#include "sfcarve/io/vdb_io.h"

namespace sfcarve {

bool PrepareOptions::IsValid(std::string* error) const {
  if (!read.IsValid(error) || !shell.IsValid(error) || !lattice.IsValid(error) ||
      !repair.IsValid(error) || !orient.IsValid(error))
    return false;
  if (!(min_auto_cell_mm >= 0) || !std::isfinite(min_auto_cell_mm)) {
    if (error) *error = "minimum automatic cell must be >= 0 mm";
    return false;
  }
  if (!base_cut.IsValid(error)) return false;
  if (!(target_cells >= 1)) {
    if (error) *error = "target cell count must be >= 1";
    return false;
  }
  return true;
}

static double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

static std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

Eigen::Vector3d recentringOrigin(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                 double voxel_mm) {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  const double far = std::max(lo.cwiseAbs().maxCoeff(), hi.cwiseAbs().maxCoeff());
  if (!(voxel_mm > 0) || !std::isfinite(far) || far <= kRecentreVoxels * voxel_mm) return origin;
  // A whole number of mm, a power of ten p >= 4 extents: the same model shifted by a round
  // amount gets the same model frame.
  const double extent = (hi - lo).maxCoeff();
  const double p = std::pow(10.0, std::max(0.0, std::ceil(std::log10(4 * extent))));
  for (int i = 0; i < 3; ++i) {
    const double c = 0.5 * (lo[i] + hi[i]);
    // |c| > 4 p: |origin| > 3.5 p and every vertex is within p of it, so v - origin is exact
    // (Sterbenz); nearer axes need no translation.
    if (std::abs(c) > 4 * p) origin[i] = p * std::round(c / p);
  }
  return origin;
}

namespace {

// Read, recentre, repair, orient, cut, body moments; *mesh_ok: `outer` is closed and oriented.
PrepareResult surface(const std::string& path, const PrepareOptions& o, const RunContext& run,
                      bool* mesh_ok_out) {
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  PrepareResult r;
  r.name = std::filesystem::path(path).stem().string();
  run.throwIfCancelled();
  auto t0 = std::chrono::steady_clock::now();
  bool mesh_ok = true;
  bool is_mesh = false;
  if (lower(std::filesystem::path(path).extension().string()) == ".vdb") {
    auto ls = readLevelSet(path, o.grid_name, run);
    r.outer = levelSetToMesh(*ls, 0.0);
    const Eigen::Matrix3d xf = readTransform(o.read);  // --units --scale --up, as for meshes
    for (auto& v : r.outer.vertices) v = xf * v;
    if (r.outer.empty()) throwError(ErrorCode::kBadInput, "level set in '" + path + "' has an empty zero surface");
    r.outer_rebuilt = true;
  } else {
    auto mr = readMesh(path, o.read, run);
    r.outer = std::move(mr.mesh);
    r.warnings = mr.warnings;
    mesh_ok = mr.topology.closed() && mr.topology.oriented();
    is_mesh = true;
  }
  double voxel_estimate = 0.0;
  {
    // Recentre a model far from the origin (see PrepareResult). The voxel is estimated as the
    // level set will choose it (the base cut below changes the bounds a little only).
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    r.outer.bounds(&lo, &hi);
    double voxel = o.shell.voxel_mm;
    if (!(voxel > 0)) {
      const double v = std::abs(meshMoments(r.outer).v);  // centred: exact far away too
      double cell = o.lattice.cell_mm > 0 ? o.lattice.cell_mm
                                          : autoCellSize(v, o.lattice.alpha_deg, o.target_cells);
      if (!(o.lattice.cell_mm > 0) && cell < o.min_auto_cell_mm) cell = o.min_auto_cell_mm;
      voxel = v > 0 && std::isfinite(cell) ? autoVoxelSize(hi - lo, cell) : 0.0;
    }
    r.origin_mm = recentringOrigin(lo, hi, voxel);
    if (!r.origin_mm.isZero())
      for (auto& p : r.outer.vertices) p -= r.origin_mm;
    voxel_estimate = std::isfinite(voxel) ? voxel : 0.0;
  }
  if (is_mesh) {
    // The printed solid (repair.h): everything below is measured on it.
    RepairOptions ro = o.repair;
    if (!(ro.voxel_mm > 0)) ro.voxel_mm = voxel_estimate;
    r.repair = repairMesh(r.outer, ro, run);
    if (r.repair.changed) {
      r.outer = std::move(r.repair.mesh);
      for (const auto& w : r.repair.warnings) r.warnings.push_back("repair: " + w);
    }
    r.repair.mesh = TriMesh();  // one copy: `outer`
    mesh_ok = true;             // closed, oriented, shells disjoint
  }
  if (o.orient.mode != OrientMode::kNone) {
    // The pose (orient.h): turned about the model frame's origin, before the cut, so the cut
    // is flat in the pose that is printed.
    r.orient = orientModel(r.outer, o.orient, run);
    if (r.orient.rotated()) r.outer = rotatedMesh(r.outer, r.orient.rotation);
  }
  if (o.base_cut.depth_mm > 0) {
    // An open input gets its holes filled first, so the section loops close.
    if (!mesh_ok && analyzeTopology(r.outer).boundary_edges > 0) r.outer = fillHoles(r.outer);
    r.base_cut = cutBase(r.outer, o.base_cut);
    r.outer = std::move(r.base_cut.mesh);
    r.base_cut.mesh = TriMesh();
    r.base_cut_applied = true;
    const MeshTopology t = analyzeTopology(r.outer);
    mesh_ok = t.closed() && t.oriented();
  }
  r.body = meshMoments(r.outer);
  if (!(std::abs(r.body.v) > 0) || !std::isfinite(r.body.v))
    throwError(ErrorCode::kBadInput, "'" + path + "' encloses no volume");
  r.read_seconds = since(t0);
  *mesh_ok_out = mesh_ok;
  return r;
}

}  // namespace

PrepareResult prepareSurface(const std::string& path, const PrepareOptions& o,
                             const RunContext& run) {
  bool mesh_ok = false;
  return surface(path, o, run, &mesh_ok);
}

PrepareResult prepare(const std::string& path, const PrepareOptions& o, const RunContext& run) {
  bool mesh_ok = false;
  PrepareResult r = surface(path, o, run, &mesh_ok);
  run.stageTime("read", r.read_seconds);

  r.cell_mm = o.lattice.cell_mm > 0 ? o.lattice.cell_mm
                                     : autoCellSize(r.body.v, o.lattice.alpha_deg, o.target_cells);
  if (!(o.lattice.cell_mm > 0) && r.cell_mm < o.min_auto_cell_mm) r.cell_mm = o.min_auto_cell_mm;
  const LatticeGeometry g = LatticeGeometry::make(r.cell_mm, o.lattice.alpha_deg);
  ShellOptions so = o.shell;
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  r.outer.bounds(&lo, &hi);
  // Cheap check before the level set is built: a shell of half the smallest extent leaves
  // nothing inside (the exact test on the eroded level set follows in buildShell).
  if (2 * o.shell.shell_mm >= (hi - lo).minCoeff()) {
    std::ostringstream m;
    m << "the shell (" << o.shell.shell_mm << " mm) is thicker than the model (smallest extent "
      << (hi - lo).minCoeff() << " mm): nothing is left to carve";
    throwError(ErrorCode::kNothingToCarve, m.str(), "ShellOptions::shell_mm");
  }
  if (so.voxel_mm <= 0) so.voxel_mm = autoVoxelSize(hi - lo, r.cell_mm);
  so.reach_mm = cellCircumradius(g) + 2 * so.voxel_mm;
  checkWorkEstimate(r.outer, r.body.v, r.cell_mm, o.lattice.alpha_deg, so.voxel_mm, so.shell_mm,
                    o.limits, o.shell.voxel_mm <= 0);  // exit 2 before any allocation
  r.shell = buildShell(r.outer, mesh_ok, so, run);
  for (auto& w : r.shell.warnings) r.warnings.push_back(w);
  if (r.shell.outer_rebuilt || r.shell.holes_filled) {
    r.outer = r.shell.outer;
    r.outer_rebuilt = r.shell.outer_rebuilt;
    r.body = meshMoments(r.outer);
  }
  r.shell.outer.triangles.clear();  // keep one copy
  r.shell.outer.vertices.clear();
  run.stageTime("shell", r.shell.seconds);

  LatticeOptions lo2 = o.lattice;
  lo2.cell_mm = r.cell_mm;
  r.lattice = classifyCells(*r.shell.interior, lo2, run);
  run.stageTime("lattice", r.lattice.seconds);
  if (r.lattice.grid->size() == 0) {
    std::ostringstream m;
    m << "model is too small for one cell: no " << r.cell_mm
      << " mm cell fits inside the eroded interior (use a smaller LatticeOptions::cell_mm or "
         "ShellOptions::shell_mm)";
    throwError(ErrorCode::kNothingToCarve, m.str());
  }
  return r;
}

}  // namespace sfcarve
