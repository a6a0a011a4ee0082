// The meshing of one colour of voids (detail/colour_mesh.h): extraction with snapping, the output
// form, the fallback ladder and the choice among its tries (voids.h, "Method").
#include "sfcarve/voids/detail/colour_mesh.h"

#include <openvdb/tools/Prune.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/geometry/mesh_cleanup.h"
#include "sfcarve/geometry/topology.h"

namespace sfcarve {
namespace {

// Points closer than this (index units, samples) are one point. Far below the 0.5-sample
// accuracy of the mesh, but above float32 resolution of world coordinates: 1e-3 of a 0.125 mm
// sample (2 mm cell, N = 16) is 1.25e-4 mm, the float32 spacing at 1000 mm.
constexpr double kWeldSamples = 1e-3;

// Pinch separation: distance (samples of samples_per_cell; index units of a colour meshed at
// that density, proportionally less on a coarser colour grid, so the same in mm) by which each
// point of a non-manifold edge created by welding is moved back toward its unsnapped position.
// Far above float32 resolution (0.02 of a 0.125 mm sample is 2.5e-3 mm), far below the
// 0.5-sample accuracy.
constexpr double kPinchSamples = 0.02;

// One extraction of a colour's grid with every vertex snapped (when the step snaps): the index
// mesh, the points before snapping, and per vertex the deviation and the snap region.
struct SnappedMesh {
  IndexMesh cm;
  std::vector<Eigen::Vector3d> unsnapped;
  std::vector<double> dev;
  std::vector<SnapInfo> info;
};

// The output form of one colour's mesh (see voids.h). Points within kWeldSamples are welded
// (index space); where that welding joins the two sides of a pinch (nonManifoldPoints: e.g. two
// parts of the void touching along a box edge, which volumeToMesh kept apart by a sample and
// snapping put on the same line) those points are moved up to kPinchSamples back toward their
// unsnapped positions and welded again (at most 3 times). Triangles with a repeated point and
// cancelling pairs are dropped, collinear caps repaired, the surface simplified (`simplify`),
// the points mapped to world mm, every coordinate rounded to float32 (what binary STL and
// slicers keep) and equal positions welded again. Whatever the topology check then says about
// the result holds for its float32 form too. `pinch`: kPinchSamples in this grid's index
// units. *moved_samples: the total pinch movement.
TriMesh cleanMesh(SnappedMesh sm, const LatticeGeometry& geom, int n, bool simplify, double pinch,
                  double* moved_samples) {
  *moved_samples = 0.0;
  std::vector<double>().swap(sm.dev);  // each buffer is released once it is consumed
  std::vector<SnapInfo>().swap(sm.info);
  std::vector<Eigen::Vector3d> xs = std::move(sm.cm.xs);
  const std::vector<Eigen::Vector3d>& unsnapped = sm.unsnapped;
  const TriangleList& cmTris = sm.cm.tris;
  TriangleList tris;
  {
    // The first round welds and tests every point; later rounds only the neighbourhood of the
    // points the previous one moved (PointWelder::Move, WeldedTriangles::Update: the same
    // result as welding and testing all points again).
    PointWelder welder(xs, kWeldSamples);
    WeldedTriangles welded(cmTris, welder.rep());
    std::vector<int32_t> ids, oldRep, everMoved;
    std::vector<Eigen::Vector3d> to;
    for (int iter = 0; iter < 3; ++iter) {
      const std::vector<uint8_t>& bad = welded.bad();
      const std::vector<int32_t>& rep = welder.rep();
      ids.clear();
      to.clear();
      for (size_t i = 0; i < xs.size(); ++i) {
        if (!bad[rep[i]]) continue;
        const Eigen::Vector3d& x = welder.Position(int32_t(i));
        const Eigen::Vector3d d = unsnapped[i] - x;
        const double len = d.norm();
        if (len <= kWeldSamples) continue;
        const double step = std::min(pinch, 0.5 * len);
        to.push_back(x + step * d / len);
        ids.push_back(int32_t(i));
        *moved_samples += step;  // bound on the distance moved (summed over iterations)
      }
      if (ids.empty()) break;
      everMoved.insert(everMoved.end(), ids.begin(), ids.end());
      const std::vector<int32_t> changed = welder.Move(ids, to, &oldRep);
      welded.Update(welder.rep(), changed, oldRep);
    }
    tris = welded.Kept(welder.rep());
    std::sort(everMoved.begin(), everMoved.end());
    everMoved.erase(std::unique(everMoved.begin(), everMoved.end()), everMoved.end());
    std::vector<Eigen::Vector3d> at;
    for (int32_t i : everMoved) at.push_back(welder.Position(i));
    for (size_t k = 0; k < everMoved.size(); ++k) xs[everMoved[k]] = at[k];
  }
  TriangleList().swap(sm.cm.tris);
  std::vector<Eigen::Vector3d>().swap(sm.unsnapped);
  repairCaps(xs, &tris);
  if (simplify) simplifyPlanar(xs, &tris);
  auto toFloatWorld = [&](const Eigen::Vector3d& x) {
    Eigen::Vector3d p = geom.toWorld(x / n);
    for (int a = 0; a < 3; ++a) p[a] = double(float(p[a]));
    return p;
  };
  // The float32 weld and what follows see only the points the triangles use (after
  // simplification a few percent of them), kept in index order. The same result as welding all
  // points: equal nonzero coordinates have equal bits, so which point of a welded group comes
  // first does not change the output; only a zero coordinate (-0 and +0 weld) could, so then
  // all points are used as before.
  TriMesh w;
  {
    std::vector<int32_t> newIndex(xs.size(), -1);
    for (const auto& t : tris)
      for (int k = 0; k < 3; ++k) newIndex[size_t(t[k])] = 0;
    bool zero = false;
    for (size_t i = 0; i < xs.size(); ++i) {
      if (newIndex[i] < 0) continue;
      newIndex[i] = int32_t(w.vertices.size());
      w.vertices.push_back(toFloatWorld(xs[i]));
      const Eigen::Vector3d& p = w.vertices.back();
      zero = zero || p[0] == 0.0 || p[1] == 0.0 || p[2] == 0.0;
    }
    if (zero) {
      w.vertices.resize(xs.size());
      for (size_t i = 0; i < xs.size(); ++i) w.vertices[i] = toFloatWorld(xs[i]);
    } else {
      for (auto& t : tris)
        for (int k = 0; k < 3; ++k) t[k] = newIndex[size_t(t[k])];
    }
  }
  w.triangles = std::move(tris);
  w = weldVertices(w, 0.0);
  w.triangles = dropDegenerateAndCancelling(w.triangles);
  if (geom.det() < 0.0) {
    for (auto& t : w.triangles) std::swap(t[1], t[2]);
  }
  TriMesh out;
  out.triangles = std::move(w.triangles);
  for (int32_t old : compactPoints(&out.triangles, w.vertices.size())) {
    out.vertices.push_back(w.vertices[old]);
  }
  return out;
}

// One try of the fallback ladder.
struct LadderStep {
  double adaptivity;
  int snap;     // snap block in voxels (snapVertex's dmax); 0 = no snapping
  bool refine;  // re-mesh with a no-merge mask where a region spans two planes
};

// The ladder (voids.h): the requested adaptivity with snapping in blocks of up to 8 voxels
// (per-voxel at adaptivity 0); the same with a no-merge mask on regions whose crossings lie on
// two parallel planes (steps, fins; only with blocks > 1); the same without snapping;
// adaptivity 0 with per-voxel snapping; plain adaptivity 0.
std::vector<LadderStep> fallbackLadder(const VoidMeshOptions& options) {
  std::vector<LadderStep> ladder;
  const int firstSnap = options.snap ? (options.adaptivity > 0.0 ? 8 : 1) : 0;
  ladder.push_back({options.adaptivity, firstSnap, false});
  if (firstSnap > 1) ladder.push_back({options.adaptivity, firstSnap, true});
  if (options.snap) ladder.push_back({options.adaptivity, 0, false});
  if (options.adaptivity > 0.0) {
    if (options.snap) ladder.push_back({0.0, 1, false});
    ladder.push_back({0.0, 0, false});
  }
  return ladder;
}

SnappedMesh extractSnapped(const VoidContext& ctx, int col, const openvdb::FloatGrid& cg,
                           const LadderStep& step, const openvdb::BoolTree::Ptr& noMerge) {
  SnappedMesh sm;
  sm.cm = extractIndexMesh(cg, step.adaptivity, noMerge);
  IndexMesh& cm = sm.cm;
  sm.unsnapped = cm.xs;
  sm.dev.assign(cm.xs.size(), 0.0);
  sm.info.resize(cm.xs.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, cm.xs.size(), 1024),
                    [&](const tbb::blocked_range<size_t>& r) {
    SurfaceScratch scratch;
    std::unique_ptr<openvdb::tree::ValueAccessor<const openvdb::BoolTree>> mask;
    if (noMerge) mask.reset(new openvdb::tree::ValueAccessor<const openvdb::BoolTree>(*noMerge));
    for (size_t i = r.begin(); i != r.end(); ++i) {
      if (step.snap > 0) {
        int block = step.snap;
        if (mask) {
          const openvdb::Coord v(int(std::floor(cm.xs[i].x() - kSampleShift)),
                                 int(std::floor(cm.xs[i].y() - kSampleShift)),
                                 int(std::floor(cm.xs[i].z() - kSampleShift)));
          if (mask->isValueOn(v)) block = 1;
        }
        cm.xs[i] = snapVertex(ctx, col, cm.xs[i], block, &sm.info[i]);
      }
      sm.dev[i] = voidSurfaceDistance(ctx, col, cm.xs[i], &scratch);
    }
  });
  return sm;
}

// A meshed try: the output form and its checks. A try whose vertices already deviate too far
// (before the output form, which only adds pinch movement) cannot pass; its output form is
// built only when the choice among failed tries needs it (`pending` until then: the try is then
// meshed again, with the same result, instead of keeping its mesh alive meanwhile).
struct Candidate {
  TriMesh world;
  MeshTopology topo;
  double dev = 0.0;     // largest vertex deviation + pinch movement, index units
  bool topoOk = false;  // closed, oriented, every shell inward
  bool pending = false;  // world/topo/topoOk are not built
};

// Builds the output form of the snapped mesh *sm (released on the way) into *cand, checks it.
void finishCandidate(const LatticeGeometry& geom, int n, bool simplify, double pinch,
                     std::shared_ptr<SnappedMesh>* sm, Candidate* cand) {
  double pinchMove = 0.0;
  // Moved when not shared with the next try (which reuses a first round), else copied.
  cand->world = sm->use_count() == 1
                    ? cleanMesh(std::move(**sm), geom, n, simplify, pinch, &pinchMove)
                    : cleanMesh(**sm, geom, n, simplify, pinch, &pinchMove);
  sm->reset();
  cand->pending = false;
  cand->dev += std::min(pinchMove, 3 * pinch);  // points moved apart at pinches
  cand->topo = analyzeTopology(cand->world);
  cand->topoOk = cand->topo.closed() && cand->topo.oriented();
  for (const auto& sh : cand->topo.shells) cand->topoOk = cand->topoOk && sh.is_void;
}

// kPinchSamples in the index units of ctx's grid (options.samples_per_cell: the fine density).
double pinchFor(const VoidContext& ctx, const VoidMeshOptions& options) {
  return ctx.n == options.samples_per_cell
             ? kPinchSamples
             : kPinchSamples * double(ctx.n) / double(options.samples_per_cell);
}

// True when ladder step b starts with the same extraction as step a.
bool sameFirstRound(const LadderStep& a, const LadderStep& b) {
  return a.adaptivity == b.adaptivity && a.snap == b.snap;
}

// Meshes colour `col` (grid `cg`) with one ladder step. With snapping and step.refine,
// regions whose vertex would have to sit on two parallel planes (a step or a fin inside a
// merged region) or that deviate too far are marked in a no-merge mask and the colour is
// re-meshed (up to 3 times); marked voxels then get a vertex each, snapped in their own voxel.
// *first: the first extraction (no mask) of the previous try when this try starts with the same
// one (the ladder's refining step repeats its predecessor's first round), else null; on return
// this try's first extraction when `next` (the following step, or null) starts with it, else
// null. Only one extraction is kept alive at a time besides *first. `finish`: build the output
// form even when the deviation is too large. *plain (when not null and this try extracts its
// first round itself): that round's points before snapping.
Candidate meshTry(const VoidContext& ctx, int col, const openvdb::FloatGrid& cg,
                  const LadderStep& step, const LatticeGeometry& geom,
                  const VoidMeshOptions& options, const LadderStep* next,
                  std::shared_ptr<SnappedMesh>* first, bool finish,
                  std::vector<Eigen::Vector3d>* plain) {
  openvdb::BoolTree::Ptr noMerge;
  std::shared_ptr<SnappedMesh> sm;
  const int rounds = step.refine ? 4 : 1;
  for (int round = 0; round < rounds; ++round) {
    if (round == 0 && *first) {
      sm = std::move(*first);
    } else {
      sm.reset();  // the previous round's mesh (its mask is built)
      sm = std::make_shared<SnappedMesh>(extractSnapped(ctx, col, cg, step, noMerge));
      if (round == 0 && plain) *plain = sm->unsnapped;
    }
    if (round == 0) {
      first->reset();
      if (next && sameFirstRound(step, *next)) *first = sm;
    }
    if (round + 1 == rounds) break;
    bool marked = false;
    if (!noMerge) noMerge = openvdb::BoolTree::Ptr(new openvdb::BoolTree(false));
    openvdb::tree::ValueAccessor<openvdb::BoolTree> acc(*noMerge);
    for (size_t i = 0; i < sm->info.size(); ++i) {
      const SnapInfo& si = sm->info[i];
      if (si.d <= 1 || !(si.step || sm->dev[i] > options.max_deviation_samples)) continue;
      for (int z = 0; z < si.d; ++z)
        for (int y = 0; y < si.d; ++y)
          for (int x = 0; x < si.d; ++x) {
            const openvdb::Coord v(si.base[0] + x, si.base[1] + y, si.base[2] + z);
            if (!acc.isValueOn(v)) {
              acc.setValueOn(v, true);
              marked = true;
            }
          }
    }
    if (!marked) break;
  }
  Candidate cand;
  for (double d : sm->dev) cand.dev = std::max(cand.dev, d);
  cand.pending = true;
  if (finish || cand.dev <= options.max_deviation_samples) {
    finishCandidate(geom, ctx.n, options.simplify, pinchFor(ctx, options), &sm, &cand);
  }
  return cand;
}

}  // namespace

// Fills colour `col`'s grid (merged into *view when not null) and meshes it down the ladder:
// the first try that is closed, oriented, inward, non-degenerate and within the deviation limit
// (all checked on the float32 form) is taken; if none is, the choice of voids.h.
ColourOut meshColour(const VoidContext& ctx, int col, const LatticeGeometry& geom,
                     const VoidMeshOptions& fine, ViewingUnion* view) {
  // On a coarser grid than fine.samples_per_cell (voids.h, local sample density) the deviation
  // limit is the same distance: fewer of this grid's samples.
  VoidMeshOptions options = fine;
  if (ctx.n != fine.samples_per_cell)
    options.max_deviation_samples *= double(ctx.n) / double(fine.samples_per_cell);
  ColourOut out;
  out.n = ctx.n;
  const VoidClock::time_point tf = VoidClock::now();
  const openvdb::FloatGrid::Ptr cg = fillVoidGrid(ctx, col, false);
  if (view) {
    std::lock_guard<std::mutex> lock(view->mutex);
    mergeVoidGridMin(view->grid.get(), *cg);
  }
  openvdb::tools::pruneLevelSet(cg->tree());
  out.fill_seconds = secondsSince(tf);
  const VoidClock::time_point tm = VoidClock::now();
  const std::vector<LadderStep> ladder = fallbackLadder(options);
  const double maxDev = options.max_deviation_samples;
  std::vector<Candidate> tried;
  std::shared_ptr<SnappedMesh> first;
  size_t chosen = SIZE_MAX;
  // A try without snapping meshes exactly the points of the first round of an earlier
  // snapping try with the same adaptivity (the same extraction before snapping): those points
  // (`plain`) are kept, and when one of them deviates too far the try cannot pass and is not
  // meshed (pending). Only for adaptivity > 0, where that extraction is small.
  std::vector<Eigen::Vector3d> plain;
  double plainAdaptivity = -1.0;
  for (size_t step = 0; step < ladder.size() && chosen == SIZE_MAX; ++step) {
    const LadderStep& ls = ladder[step];
    if (ls.snap == 0 && ls.adaptivity == plainAdaptivity) {
      std::vector<double> dev(plain.size(), 0.0);
      tbb::parallel_for(tbb::blocked_range<size_t>(0, plain.size(), 1024),
                        [&](const tbb::blocked_range<size_t>& r) {
        SurfaceScratch scratch;
        for (size_t i = r.begin(); i != r.end(); ++i) {
          dev[i] = voidSurfaceDistance(ctx, col, plain[i], &scratch);
        }
      });
      double d = 0.0;
      for (double v : dev) d = std::max(d, v);
      std::vector<Eigen::Vector3d>().swap(plain);
      plainAdaptivity = -1.0;
      if (d > maxDev) {
        first.reset();
        Candidate cand;
        cand.dev = d;
        cand.pending = true;
        tried.push_back(std::move(cand));
        continue;
      }
    }
    bool wantPlain = false;  // a later try meshes this try's first round unsnapped
    for (size_t k = step + 1; k < ladder.size(); ++k) {
      wantPlain = wantPlain || (ladder[k].snap == 0 && ladder[k].adaptivity == ls.adaptivity);
    }
    wantPlain = wantPlain && ls.snap > 0 && ls.adaptivity > 0.0 && !first;
    if (wantPlain) plainAdaptivity = ls.adaptivity;
    Candidate cand = meshTry(ctx, col, *cg, ls, geom, options,
                             step + 1 < ladder.size() ? &ladder[step + 1] : nullptr, &first,
                             false, wantPlain ? &plain : nullptr);
    if (!cand.pending && cand.topoOk && cand.topo.degenerate_triangles == 0 &&
        cand.dev <= maxDev) {
      chosen = tried.size();
    }
    tried.push_back(std::move(cand));
  }
  first.reset();
  out.passed = chosen == 0;
  if (chosen == SIZE_MAX) {  // the choice among failed tries needs every output form
    for (size_t i = 0; i < tried.size(); ++i) {
      if (!tried[i].pending) continue;
      std::shared_ptr<SnappedMesh> none;
      tried[i] = meshTry(ctx, col, *cg, ladder[i], geom, options, nullptr, &none, true, nullptr);
    }
  }
  // None passed: the first closed, oriented one within the deviation limit (zero-area
  // triangles with distinct float32 points allowed); else (features thinner than a sample,
  // e.g. tau_min N < 1, that no vertex placement resolves) the closed, oriented,
  // non-degenerate try with the smallest deviation (ties: the earlier, coarser try); else the
  // closed, oriented one with the smallest deviation; else the last.
  for (size_t i = 0; i < tried.size() && chosen == SIZE_MAX; ++i) {
    if (tried[i].topoOk && tried[i].dev <= maxDev) chosen = i;
  }
  for (int pass = 0; pass < 2 && chosen == SIZE_MAX; ++pass) {
    for (size_t i = 0; i < tried.size(); ++i) {
      if (!tried[i].topoOk || (pass == 0 && tried[i].topo.degenerate_triangles > 0)) continue;
      if (chosen == SIZE_MAX || tried[i].dev < tried[chosen].dev) chosen = i;
    }
  }
  if (chosen == SIZE_MAX) chosen = tried.size() - 1;
  Candidate& best = tried[chosen];
  out.fallback = chosen > 0;
  out.closed = best.topoOk;
  out.degenerate = best.topo.degenerate_triangles;
  out.dev = best.dev;
  out.shells = best.topo.shells.size();
  out.world = std::move(best.world);
  out.mesh_seconds = secondsSince(tm);
  return out;
}

}  // namespace sfcarve
