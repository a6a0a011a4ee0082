#include "sfcarve/model/shell.h"

#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tree/LeafManager.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#define SFCARVE_CANCEL_OPENVDB
#include "sfcarve/core/detail/cancel_hooks.h"
#include "sfcarve/geometry/body.h"
#include "sfcarve/core/error.h"
#include "sfcarve/geometry/topology.h"

namespace sfcarve {

namespace {

// Polls the run's cancel state (cancel_hooks.h) and counts meshToVolume's percentages on a
// WorkMeter (run_context.h).
struct ProgressInterrupter final : CancelInterrupter {
  explicit ProgressInterrupter(const RunContext& r)
      : CancelInterrupter(r), meter(r, "shell (distance field)", "%", 100) {}
  WorkMeter meter;
  std::atomic<int> last{0};
  bool wasInterrupted(int percent = -1) override {
    if (percent > 0) {
      int prev = last.load();
      while (percent > prev && !last.compare_exchange_weak(prev, percent)) {
      }
      if (percent > prev) meter.add(percent - prev);
    }
    return run.cancelRequested();
  }
};

}  // namespace

bool ShellOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (!(voxel_mm >= 0.0) || !std::isfinite(voxel_mm)) return fail("ShellOptions::voxel_mm must be >= 0 mm (0 = automatic)");
  if (!(shell_mm >= 0.0) || !std::isfinite(shell_mm)) return fail("ShellOptions::shell_mm must be >= 0 mm");
  if (!(reach_mm >= 0.0) || !std::isfinite(reach_mm))
    return fail("the shell's reach must be >= 0 mm (0 = 3 voxels)");
  return true;
}

double autoVoxelSize(const Eigen::Vector3d& size, double cell_mm) {
  const double L = size.maxCoeff();
  double v = cell_mm > 0 ? cell_mm / 5.0 : L / 200.0;
  v = std::min(v, L / 150.0);
  v = std::max(v, L / 1000.0);
  // Two significant digits, so the printed value is the value used.
  const double p = std::pow(10.0, std::floor(std::log10(v)) - 1);
  return std::round(v / p) * p;
}

TriMesh levelSetToMesh(const openvdb::FloatGrid& grid, double adaptivity) {
  std::vector<openvdb::Vec3s> pts;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(grid, pts, tris, quads, 0.0, adaptivity);
  TriMesh m;
  m.vertices.reserve(pts.size());
  for (const auto& p : pts) m.vertices.emplace_back(p.x(), p.y(), p.z());
  for (const auto& t : tris) m.triangles.push_back({int32_t(t[0]), int32_t(t[1]), int32_t(t[2])});
  for (const auto& q : quads) {
    m.triangles.push_back({int32_t(q[0]), int32_t(q[1]), int32_t(q[2])});
    m.triangles.push_back({int32_t(q[0]), int32_t(q[2]), int32_t(q[3])});
  }
  // volumeToMesh's winding is not documented: orient outward by the signed volume.
  if (meshMoments(m).v < 0)
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  return m;
}

namespace {

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Interior grid = surface + shell (erosion by a constant offset of a distance field).
// Deep inside, beyond the interior band, meshToVolume leaves inactive values of -background;
// they are replaced by -depth_mm, the band depth, which is still an upper bound on the true
// signed distance there, so every stored value is >= the true distance (conservative).
void finishShell(ShellResult& r, const ShellOptions& o, double depth_mm) {
  const float background = r.surface->background();
  if (o.keep_surface) {
    r.interior = r.surface->deepCopy();
  } else {
    r.interior = std::move(r.surface);  // same values as from a copy, one grid in memory
  }
  r.interior->setName("shell");
  const float shift = float(o.shell_mm);
  const float deep = float(-depth_mm);
  // Leaf voxels in parallel (each leaf is written by one task), the few tiles serially; then
  // the inside voxels are counted as integers (the same count as one serial loop).
  openvdb::FloatTree& tree = r.interior->tree();
  const auto deepen = [&](float v, bool on) { return (!on && v < 0 ? deep : v) + shift; };
  openvdb::tree::LeafManager<openvdb::FloatTree> leaves(tree);
  std::vector<int64_t> inside(leaves.leafCount(), 0);
  leaves.foreach([&](openvdb::FloatTree::LeafNodeType& leaf, size_t i) {
    float* v = leaf.buffer().data();
    const auto& on = leaf.getValueMask();
    int64_t k = 0;
    for (openvdb::Index j = 0; j < openvdb::FloatTree::LeafNodeType::SIZE; ++j) {
      v[j] = deepen(v[j], on.isOn(j));
      k += v[j] < 0;
    }
    inside[i] = k;
  });
  int64_t n = 0;
  for (const int64_t k : inside) n += k;
  auto tiles = tree.beginValueAll();
  tiles.setMaxDepth(openvdb::FloatTree::ValueAllIter::LEAF_DEPTH - 1);  // tiles only
  for (; tiles; ++tiles) {
    const float v = deepen(*tiles, tiles.isValueOn());
    tiles.setValue(v);
    if (v < 0) n += int64_t(tiles.getVoxelCount());
  }
  tree.root().setBackground(background + shift, false);
  // Voxel estimate of the interior volume (inside voxels and tiles).
  const double vox = r.voxel_mm * r.voxel_mm * r.voxel_mm;
  r.interior_volume_mm3 = n * vox;
  if (n == 0)
    throwError(ErrorCode::kNothingToCarve,
               "the shell (" + std::to_string(o.shell_mm) +
                   " mm) is thicker than the model: nothing is left to carve",
               "ShellOptions::shell_mm");
}

}  // namespace

TriMesh fillHoles(const TriMesh& mesh) {
  // Boundary edges (used once, a->b) chain into loops; each loop is closed by a fan around its
  // centroid whose triangles use every boundary edge in the opposite direction (b->a).
  std::map<std::pair<int32_t, int32_t>, int> use;
  for (const auto& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = t[k], b = t[(k + 1) % 3];
      auto rev = use.find({b, a});
      if (rev != use.end() && rev->second > 0) --rev->second;
      else ++use[{a, b}];
    }
  std::map<int32_t, int32_t> next;  // boundary edge a->b, keyed by b (the fan walks b->a)
  for (const auto& [e, n] : use)
    if (n > 0) next[e.second] = e.first;
  TriMesh out = mesh;
  while (!next.empty()) {
    std::vector<int32_t> loop;
    int32_t v = next.begin()->first;
    while (next.count(v)) {
      loop.push_back(v);
      const int32_t w = next[v];
      next.erase(v);
      v = w;
    }
    if (loop.size() < 3) continue;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int32_t q : loop) c += mesh.vertices[size_t(q)];
    out.vertices.push_back(c / double(loop.size()));
    const int32_t ci = int32_t(out.vertices.size() - 1);
    for (size_t k = 0; k < loop.size(); ++k)
      out.triangles.push_back({loop[k], loop[(k + 1) % loop.size()], ci});
  }
  return out;
}

ShellResult buildShell(const TriMesh& mesh, bool mesh_ok, const ShellOptions& o,
                       const RunContext& run) {
  std::string err;
  if (!o.IsValid(&err)) throwError(ErrorCode::kBadOptions, err);
  openvdb::initialize();
  const auto t0 = std::chrono::steady_clock::now();
  ShellResult r;
  Eigen::Vector3d lo, hi;
  if (!mesh.bounds(&lo, &hi)) throwError(ErrorCode::kBadInput, "mesh has no vertices");
  r.voxel_mm = o.voxel_mm > 0 ? o.voxel_mm : autoVoxelSize(hi - lo, 0.0);
  const double reach = o.reach_mm > 0 ? o.reach_mm : 3 * r.voxel_mm;
  auto xform = openvdb::math::Transform::createLinearTransform(r.voxel_mm);
  std::vector<openvdb::Vec3s> pts;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  // A mesh with holes gets its boundary loops filled first: the sign of meshToVolume's flood
  // fill would leak through them. Orientation does not matter to meshToVolume.
  TriMesh closed;
  const TriMesh* src = &mesh;
  if (!mesh_ok && !analyzeTopology(mesh).closed()) {
    closed = fillHoles(mesh);
    src = &closed;
  }
  pts.reserve(src->vertices.size());
  for (const auto& v : src->vertices)
    pts.push_back(xform->worldToIndex(openvdb::Vec3d(v.x(), v.y(), v.z())));
  for (const auto& t : src->triangles) tris.emplace_back(t[0], t[1], t[2]);
  const float ex = 3.0f;
  const float in = float(std::ceil((o.shell_mm + reach) / r.voxel_mm) + 3.0);
  openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(pts, tris);
  ProgressInterrupter stop(run);
#if defined(SFCARVE_OPENVDB_LIBRARY_INSTANCES) && defined(OPENVDB_USE_EXPLICIT_INSTANTIATION)
  // The sanitizer build (CMakeLists.txt): passed as its base class, so the explicit instantiation
  // of meshToVolume for util::NullInterrupter& in OpenVDB's library is used (MeshToVolume.h) and
  // this file does not compile a copy of its own (about 60 s less CPU); wasInterrupted is
  // virtual, so the progress and the cancel still work.
  openvdb::util::NullInterrupter& interrupter = stop;
#else
  ProgressInterrupter& interrupter = stop;  // compiled here, at the build's optimisation level
#endif
  r.surface = openvdb::tools::meshToVolume<openvdb::FloatGrid>(interrupter, adapter, *xform, ex, in);
  run.throwIfCancelled();
  r.surface->setName("surface");
  r.surface->setGridClass(openvdb::GRID_LEVEL_SET);
  MeshTopology filled;
  if (src == &closed) filled = analyzeTopology(closed);
  if (mesh_ok) {
    r.outer = mesh;
  } else if (src == &closed && filled.closed() && filled.oriented()) {
    r.outer = std::move(closed);
    if (meshMoments(r.outer).v < 0)
      for (auto& t : r.outer.triangles) std::swap(t[1], t[2]);
    r.holes_filled = true;
    r.warnings.push_back("the holes of the input mesh are filled (" +
                         std::to_string(r.outer.triangles.size() - mesh.triangles.size()) +
                         " fan triangles); its own triangles are kept as the outer surface");
  } else {
    r.outer = levelSetToMesh(*r.surface, 0.0);
    r.outer_rebuilt = true;
    r.warnings.push_back(
        "the outer surface is rebuilt from the level set (voxel " +
        std::to_string(r.voxel_mm) + " mm) because the input mesh is not closed and consistently oriented");
  }
  finishShell(r, o, in * r.voxel_mm);
  r.seconds = seconds(t0);
  return r;
}

}  // namespace sfcarve
