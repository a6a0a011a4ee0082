#include "sfcarve/optimize/dither.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "sfcarve/core/detail/blocks.h"
#include "sfcarve/core/error.h"
#include "sfcarve/core/union_find.h"

namespace sfcarve {

double tauMinFromMm(const LatticeGeometry& geom, double t_min_mm) {
  return t_min_mm / geom.delta();
}

bool DitherOptions::IsValid(std::string* error) const {
  if (!(tau_min > 0.0 && tau_min <= 0.5)) {
    if (error) *error = "dither: tau_min must be in (0, 0.5] lattice units";
    return false;
  }
  return true;
}

std::vector<int32_t> labelCavities(size_t n, const std::vector<std::pair<int32_t, int32_t>>& links,
                                   int64_t* count) {
  UnionFind uf(n);  // root = lowest id
  std::vector<uint8_t> linked(n, 0);
  for (const auto& [a, b] : links) {
    uf.unite(a, b);
    linked[size_t(a)] = linked[size_t(b)] = 1;
  }
  std::vector<int32_t> cavity(n, -1);
  *count = 0;
  for (size_t c = 0; c < n; ++c) {
    if (!linked[c]) continue;
    const int32_t r = uf.find(int32_t(c));
    if (r == int32_t(c))
      cavity[c] = int32_t((*count)++);  // lowest id visited first
    else
      cavity[c] = cavity[size_t(r)];
  }
  return cavity;
}

void relabelCavities(DitherResult* d) {
  const Structure& s = d->structure;
  const CellGrid& g = *s.grid;
  std::vector<std::pair<int32_t, int32_t>> links;
  d->opened_faces.clear();
  for (size_t c = 0; c < g.size(); ++c) {
    for (int a = 0; a < 3; ++a) {
      Ijk below = g.cells[c];
      below[a] -= 1;
      const int32_t b = g.find(below);
      if (b < 0 || !(s.off[size_t(b)][size_t(2 * a + 1)] + s.off[c][size_t(2 * a)] <= 0.0)) {
        continue;
      }
      d->opened_faces.push_back(Face{a, g.cells[c]});
      links.emplace_back(int32_t(c), b);
    }
  }
  sortFacesByLevel(&d->opened_faces);  // made in (cell id, axis) order
  d->num_opened_faces = int64_t(d->opened_faces.size());
  d->cavity = labelCavities(g.size(), links, &d->num_cavities);
}

DitherResult dither(const std::shared_ptr<const CellGrid>& grid, const std::vector<double>& tau,
                    const DitherOptions& options, const DitherResult* previous,
                    const RunContext& run) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throwError(ErrorCode::kBadOptions, why);
  if (!grid) throwError(ErrorCode::kBadInput, "dither: no grid");
  const size_t n = grid->size();
  if (tau.size() != n) throwError(ErrorCode::kBadInput, "dither: tau size does not match grid");
  for (const double t : tau)
    if (!std::isfinite(t) || t < 0.0 || t > 0.5)
      throwError(ErrorCode::kBadInput, "dither: tau outside [0, 0.5]");
  const bool use_previous = previous && options.keep_cavities && !options.naive;
  if (use_previous && previous->cavity.size() != n)
    throwError(ErrorCode::kBadInput, "dither: previous result is for another grid");

  const double tmin = options.tau_min, half = 0.5 * options.tau_min;
  DitherResult r;
  r.tau_min = tmin;
  // The final structure with nothing opened (= naive): ghost walls tau_min, others tau.
  r.structure.grid = grid;
  r.structure.off.resize(n);
  constexpr size_t kBlock = 1 << 15;
  std::vector<int64_t> ghosts(numBlocks(n, kBlock), 0);  // per block, added as integers
  forEachBlock(n, kBlock, [&](size_t begin, size_t end, size_t b) {
    for (size_t c = begin; c < end; ++c) {
      const bool ghost = tau[c] <= tmin;
      ghosts[b] += ghost;
      r.structure.off[c].fill(ghost ? tmin : tau[c]);
    }
  });
  for (const int64_t g : ghosts) r.num_ghosts += g;
  r.cavity.assign(n, -1);
  if (options.naive) {
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return r;
  }

  SupportState state(r.structure);  // every face present
  std::vector<uint8_t> in_a(n, 0);
  std::vector<std::pair<int32_t, int32_t>> links;  // opened faces as (lower cell, upper cell)
  std::vector<int32_t> trial;

  // Kept cavities of the previous iteration.
  if (use_previous) {
    int64_t prev_count = 0;
    for (const int32_t id : previous->cavity) prev_count = std::max<int64_t>(prev_count, id + 1);
    std::vector<uint8_t> dissolve(size_t(prev_count), 0), exists(size_t(prev_count), 0);
    for (size_t c = 0; c < n; ++c) {
      const int32_t id = previous->cavity[c];
      if (id < 0) continue;
      exists[size_t(id)] = 1;
      if (tau[c] > half) dissolve[size_t(id)] = 1;
    }
    std::vector<std::vector<int32_t>> faces_of(static_cast<size_t>(prev_count));
    for (const Face& f : previous->opened_faces) {
      const int32_t sl = state.slot(f);
      if (sl < 0) throwError(ErrorCode::kBadInput, "dither: previous opened face not interior");
      const int32_t up = sl / 3, down = state.neighbors(up)[size_t(2 * f.axis)];
      const int32_t id = previous->cavity[size_t(up)];
      if (id < 0 || previous->cavity[size_t(down)] != id)
        throwError(ErrorCode::kBadInput, "dither: previous opened face outside its cavity");
      faces_of[size_t(id)].push_back(sl);
    }
    std::vector<uint8_t> kept(size_t(prev_count), 0);
    for (int64_t id = 0; id < prev_count; ++id) {
      if (!exists[size_t(id)]) continue;
      if (dissolve[size_t(id)] || !state.tryOpen(faces_of[size_t(id)])) {
        ++r.num_dropped_cavities;
        continue;
      }
      kept[size_t(id)] = 1;
      ++r.num_kept_cavities;
      for (const int32_t sl : faces_of[size_t(id)]) {
        links.emplace_back(state.neighbors(sl / 3)[size_t(2 * (sl % 3))], sl / 3);
      }
    }
    for (size_t c = 0; c < n; ++c)
      if (previous->cavity[c] >= 0 && kept[size_t(previous->cavity[c])]) in_a[c] = 1;
  }

  // DFS with an explicit stack of (cell, next neighbour direction).
  std::vector<std::pair<int32_t, int>> stack;
  for (size_t seed = 0; seed < n; ++seed) {
    if (in_a[seed] || !(tau[seed] < half)) continue;
    run.throwIfCancelled();
    ++r.num_seeds;
    in_a[seed] = 1;
    stack.emplace_back(int32_t(seed), 0);
    while (!stack.empty()) {
      auto& top = stack.back();
      if (top.second == 6) {
        stack.pop_back();
        continue;
      }
      const int32_t vj = state.neighbors(top.first)[size_t(top.second++)];
      if (vj < 0 || in_a[size_t(vj)] || !(tau[size_t(vj)] < half)) continue;
      // Faces between Vj and its neighbours in A.
      trial.clear();
      const auto& nb = state.neighbors(vj);
      for (int d = 0; d < 6; ++d) {
        const int32_t m = nb[size_t(d)];
        if (m < 0 || !in_a[size_t(m)]) continue;
        trial.push_back((d & 1) ? 3 * m + d / 2 : 3 * vj + d / 2);  // face of the upper cell
      }
      if (!state.tryOpen(trial)) {
        ++r.num_refused;
        continue;
      }
      for (const int32_t sl : trial) {
        links.emplace_back(state.neighbors(sl / 3)[size_t(2 * (sl % 3))], sl / 3);
      }
      in_a[size_t(vj)] = 1;
      stack.emplace_back(vj, 0);  // invalidates `top`; not used below
    }
  }

  state.applyOpenings(&r.structure);
  r.opened_faces = state.absentFaces();  // every face opened above, sorted by faceLess
  r.num_opened_faces = int64_t(r.opened_faces.size());
  r.cavity = labelCavities(n, links, &r.num_cavities);
  r.num_face_evaluations = state.evaluations();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace sfcarve
