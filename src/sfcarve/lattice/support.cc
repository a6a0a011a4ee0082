#include "sfcarve/lattice/support.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <functional>
#include <string>

#include "sfcarve/core/detail/blocks.h"
#include "sfcarve/core/error.h"

namespace sfcarve {

bool faceLess(const Face& a, const Face& b) {
  const int sa = a.v.sum(), sb = b.v.sum();
  if (sa != sb) return sa < sb;
  for (int d = 0; d < 3; ++d)
    if (a.v[d] != b.v[d]) return a.v[d] < b.v[d];
  return a.axis < b.axis;
}

void sortFacesByLevel(std::vector<Face>* faces) {
  std::vector<Face>& f = *faces;
  if (f.size() < 2) return;
  const auto lexLess = [](const Face& a, const Face& b) {
    for (int d = 0; d < 3; ++d)
      if (a.v[d] != b.v[d]) return a.v[d] < b.v[d];
    return a.axis < b.axis;
  };
  bool lex = true;
  int lo = f[0].v.sum(), hi = lo;
  for (size_t k = 1; k < f.size(); ++k) {
    lex = lex && lexLess(f[k - 1], f[k]);
    lo = std::min(lo, f[k].v.sum());
    hi = std::max(hi, f[k].v.sum());
  }
  if (!lex) {
    std::sort(f.begin(), f.end(), faceLess);
    return;
  }
  // Stable by level: within a level the (i, j, k, axis) order is kept, which is faceLess.
  std::vector<size_t> start(size_t(hi - lo) + 2, 0);
  for (const Face& x : f) ++start[size_t(x.v.sum() - lo) + 1];
  for (size_t k = 1; k < start.size(); ++k) start[k] += start[k - 1];
  std::vector<Face> out(f.size());
  for (const Face& x : f) out[start[size_t(x.v.sum() - lo)]++] = x;
  f.swap(out);
}

// ---------------------------------------------------------------------------------------------
// Independent full checker: a literal transcription of the rule, on Ijk arithmetic and
// Structure::faceMaterial only (no shared code with SupportState).
// ---------------------------------------------------------------------------------------------
bool isSupportFree(const Structure& s, std::vector<Face>* unsupported) {
  if (unsupported) unsupported->clear();
  if (!s.grid) throwError(ErrorCode::kInternal, "isSupportFree: structure without grid");
  const CellGrid& g = *s.grid;
  if (s.off.size() != g.size())
    throwError(ErrorCode::kInternal, "isSupportFree: offsets do not match the grid");
  const auto unit = [](int axis) {
    Ijk e = Ijk::Zero();
    e[axis] = 1;
    return e;
  };

  // Every face touching at least one carvable cell: F_a(c) and F_a(c + e_a) for each cell c,
  // grouped by level L = i+j+k of v (a counting sort) and, within each level, sorted by a
  // 64-bit key whose integer order is faceLess order ((i, j, k, axis), each relative to its
  // minimum: 3 x 20 + 2 bits) and made unique. Each level is a range [begin, end) of `keys`.
  const size_t nc = g.size();
  Ijk lo = Ijk::Zero(), hi = Ijk::Zero();
  if (nc > 0) {
    lo = hi = g.cells[0];
    for (const Ijk& c : g.cells) {
      lo = lo.cwiseMin(c);
      hi = hi.cwiseMax(c);
    }
  }
  const Ijk span = hi + Ijk::Ones() - lo;  // face corners v - lo are in [0, span]
  if (!(span.array() < (1 << 20)).all())
    throwError(ErrorCode::kInternal, "isSupportFree: grid wider than 2^20 cells");
  const int level_lo = lo.sum();
  const size_t num_levels = size_t(span.sum()) + 1;
  const auto keyOf = [&](const Face& f) {
    const Ijk r = f.v - lo;
    return (uint64_t(r.x()) << 42) | (uint64_t(r.y()) << 22) | (uint64_t(r.z()) << 2) |
           uint64_t(f.axis);
  };
  const auto faceOf = [&](uint64_t k) {
    return Face{int(k & 3), Ijk(lo + Ijk(int((k >> 42) & 0xfffff), int((k >> 22) & 0xfffff),
                                         int((k >> 2) & 0xfffff)))};
  };
  std::vector<size_t> begin(num_levels + 1, 0), end(num_levels, 0);
  for (const Ijk& c : g.cells) {
    begin[size_t(c.sum() - level_lo) + 1] += 3;  // F_a(c)
    begin[size_t(c.sum() - level_lo) + 2] += 3;  // F_a(c + e_a)
  }
  for (size_t l = 1; l <= num_levels; ++l) begin[l] += begin[l - 1];
  DefaultInitVector<uint64_t> keys(6 * nc);
  {
    std::vector<size_t> at(begin.begin(), begin.end() - 1);
    for (const Ijk& c : g.cells) {
      const size_t l = size_t(c.sum() - level_lo);
      for (int a = 0; a < 3; ++a) {
        keys[at[l]++] = keyOf(Face{a, c});
        keys[at[l + 1]++] = keyOf(Face{a, Ijk(c + unit(a))});
      }
    }
  }
  // Duplicates are equal keys, so the sorted unique list of a level does not depend on how the
  // levels are split among threads.
  tbb::parallel_for(tbb::blocked_range<size_t>(0, num_levels, 1), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t l = r.begin(); l < r.end(); ++l) {
      const auto b = keys.begin() + std::ptrdiff_t(begin[l]), e = keys.begin() + std::ptrdiff_t(begin[l + 1]);
      std::sort(b, e);
      end[l] = size_t(std::unique(b, e) - keys.begin());
    }
  });

  // ok[n]: face keys[n] is present and supported. Faces not listed are the shell: ok. The
  // holders of a face of level L have level L - 1, so the faces of one level are evaluated
  // independently (in parallel) after the level below, and looked up in the level below.
  std::vector<uint8_t> ok(keys.size(), 0), bad(keys.size(), 0);
  for (size_t l = 0; l < num_levels; ++l) {
    const size_t lb = l > 0 ? begin[l - 1] : 0, le = l > 0 ? end[l - 1] : 0;
    const auto okOf = [&](const Face& f) {
      if ((f.v - lo).minCoeff() < 0) return true;  // below every listed face: shell
      const uint64_t k = keyOf(f);
      const auto it = std::lower_bound(keys.begin() + std::ptrdiff_t(lb),
                                       keys.begin() + std::ptrdiff_t(le), k);
      if (it == keys.begin() + std::ptrdiff_t(le) || *it != k) return true;
      return ok[size_t(it - keys.begin())] != 0;
    };
    tbb::parallel_for(tbb::blocked_range<size_t>(begin[l], end[l], 1024),
                      [&](const tbb::blocked_range<size_t>& r) {
      for (size_t n = r.begin(); n < r.end(); ++n) {
        const Face f = faceOf(keys[n]);
        const int a = f.axis;
        const Ijk& v = f.v;
        const bool present = s.faceMaterial(a, v) > 0.0;
        // Every face here has at least one carvable side, so (support.h, docs/method.md section
        // 8.2) no edge is grounded by a non-carvable cell: each lower edge needs a holder.
        bool supported = true;
        for (int t = 0; t < 2 && supported; ++t) {
          // Lower edge (v, e_b); cc is the remaining axis.
          const int b = (a + 1 + t) % 3;
          const int cc = 3 - a - b;
          const Ijk ea = unit(a), ec = unit(cc);
          supported = okOf(Face{a, Ijk(v - ec)}) || okOf(Face{cc, Ijk(v - ea)});
        }
        ok[n] = present && supported;
        bad[n] = present && !supported;
      }
    });
  }
  bool all = true;
  for (size_t l = 0; l < num_levels; ++l)
    for (size_t n = begin[l]; n < end[l]; ++n) {
      if (!bad[n]) continue;
      all = false;
      if (unsupported) unsupported->push_back(faceOf(keys[n]));
    }
  return all;
}

// ---------------------------------------------------------------------------------------------
// Incremental state.
// ---------------------------------------------------------------------------------------------
SupportState::SupportState(const Structure& s) {
  if (!s.grid) throwError(ErrorCode::kInternal, "SupportState: structure without grid");
  grid_keep_ = s.grid;
  grid_ = grid_keep_.get();
  const CellGrid& g = *grid_;
  const size_t n = g.size();
  if (s.off.size() != n) throwError(ErrorCode::kInternal, "SupportState: offsets/grid mismatch");
  // Every table below is a pure function of the grid (and of s for presence), filled by cells
  // or slots in parallel blocks that write disjoint entries: the result does not depend on the
  // thread count. The vectors do not zero their memory first (DefaultInit), so each page is
  // first touched by the block that fills it.
  constexpr size_t kBlock = 4096;
  const size_t ns = 6 * n;
  nbr_.resize(n);
  kind_.resize(ns);
  level_.resize(ns);
  present_.resize(ns);
  supported_.resize(ns);
  ok_.resize(ns);
  queued_.resize(ns);
  holders_.resize(ns);
  dependents_.resize(ns);
  const auto unit = [](int axis) {
    Ijk e = Ijk::Zero();
    e[axis] = 1;
    return e;
  };
  // Per block: whether every tracked face is present.
  std::vector<uint8_t> all_present(numBlocks(n, kBlock), 1);
  // Per cell c at p: its neighbours and its six slots, F_a(p) (slot 3c + a) and F_a(p + e_a)
  // (3n + 3c + a). Every holder and dependent of these faces is a face F_x(w) with w and w - e_x
  // in p + {-1, 0, 1}^3, so the 27 cell ids around p are looked up once.
  forEachBlock(n, kBlock, [&](size_t begin, size_t end, size_t block) {
    for (size_t c = begin; c < end; ++c) {
      const Ijk& p = g.cells[c];
      int32_t around[27];
      for (int z = -1; z <= 1; ++z)
        for (int y = -1; y <= 1; ++y)
          for (int x = -1; x <= 1; ++x)
            around[(x + 1) + 3 * (y + 1) + 9 * (z + 1)] = g.find(Ijk(p + Ijk(x, y, z)));
      const auto idAt = [&](const Ijk& o) {
        return around[(o.x() + 1) + 3 * (o.y() + 1) + 9 * (o.z() + 1)];
      };
      // Canonical slot of F_x(p + o), -1 for a shell face.
      const auto slotAt = [&](int x, const Ijk& o) -> int32_t {
        const int32_t up = idAt(o);
        if (up >= 0) return 3 * up + x;
        const int32_t dn = idAt(Ijk(o - unit(x)));
        return dn >= 0 ? int32_t(3 * n) + 3 * dn + x : -1;
      };
      for (int a = 0; a < 3; ++a) {
        nbr_[c][2 * a] = idAt(Ijk(-unit(a)));
        nbr_[c][2 * a + 1] = idAt(unit(a));
      }
      const int lvl = p.sum();
      for (int a = 0; a < 3; ++a) {
        const size_t lo = 3 * c + size_t(a), hi = 3 * n + 3 * c + size_t(a);
        level_[lo] = lvl;      // F_a(cell c)
        level_[hi] = lvl + 1;  // F_a(cell c + e_a)
        const int32_t below = nbr_[c][2 * a];
        if (below >= 0) {
          kind_[lo] = kInterior;
          present_[lo] = s.off[size_t(below)][size_t(2 * a + 1)] + s.off[c][size_t(2 * a)] > 0.0;
          if (!present_[lo]) all_present[block] = 0;
        } else {
          kind_[lo] = kBoundary;
          present_[lo] = 1;
        }
        kind_[hi] = nbr_[c][2 * a + 1] < 0 ? kBoundary : kUnused;
        present_[hi] = nbr_[c][2 * a + 1] < 0 ? 1 : 0;
        supported_[lo] = supported_[hi] = 1;
        ok_[lo] = present_[lo];
        ok_[hi] = present_[hi];
        queued_[lo] = queued_[hi] = 0;
        holders_[hi] = dependents_[hi] = {-1, -1, -1, -1};
        // The face F_a(v) with v = p + o: holders of its lower edges and the faces it holds.
        for (int side = 0; side < 2; ++side) {
          const size_t sl = side == 0 ? lo : hi;
          if (kind_[sl] == kUnused) continue;
          const Ijk o = side == 0 ? Ijk::Zero() : unit(a);
          for (int t = 0; t < 2; ++t) {
            const int bb = (a + 1 + t) % 3, cc = 3 - a - bb;  // edge (v, e_bb)
            holders_[sl][size_t(2 * t)] = slotAt(a, Ijk(o - unit(cc)));
            holders_[sl][size_t(2 * t + 1)] = slotAt(cc, Ijk(o - unit(a)));
            // F_a(v) holds F_a(v + e_y) and F_y(v + e_y), y != a (here y = bb).
            dependents_[sl][size_t(2 * t)] = slotAt(a, Ijk(o + unit(bb)));
            dependents_[sl][size_t(2 * t + 1)] = slotAt(bb, Ijk(o + unit(bb)));
          }
        }
      }
    }
  });
  // With every tracked face present, every face is supported (by induction on i+j+k: each
  // holder is present and, being lower, supported; shell holders always are), which is the
  // state already set. Otherwise one pass over the slots in increasing level.
  if (std::all_of(all_present.begin(), all_present.end(), [](uint8_t x) { return x != 0; }))
    return;

  // In level order (holders are one level below): one serial pass.
  for (const int32_t sl : byLevel()) {
    supported_[size_t(sl)] = evalSupported(sl);
    ok_[size_t(sl)] = present_[size_t(sl)] && supported_[size_t(sl)];
    if (present_[size_t(sl)] && !supported_[size_t(sl)]) ++num_unsupported_;
  }
}

void SupportState::buildLevelOrder() const {
  // Slots by level: a counting sort, by slot within a level.
  const size_t ns = kind_.size();
  int min_level = 0, max_level = 0;
  bool first = true;
  for (size_t sl = 0; sl < ns; ++sl) {
    if (kind_[sl] == kUnused) continue;
    if (first || level_[sl] < min_level) min_level = level_[sl];
    if (first || level_[sl] > max_level) max_level = level_[sl];
    first = false;
  }
  std::vector<int32_t> count(size_t(max_level - min_level) + 2, 0);
  for (size_t sl = 0; sl < ns; ++sl)
    if (kind_[sl] != kUnused) ++count[size_t(level_[sl] - min_level) + 1];
  for (size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
  level_start_ = count;  // [k]: first entry of level min_level + k
  by_level_.assign(size_t(count.back()), 0);
  for (size_t sl = 0; sl < ns; ++sl)
    if (kind_[sl] != kUnused)
      by_level_[size_t(count[size_t(level_[sl] - min_level)]++)] = int32_t(sl);
  level_order_built_ = true;
}

void SupportState::restore(const Marks& m) {
  if (m.present.size() != present_.size() || m.supported.size() != supported_.size())
    throwError(ErrorCode::kInternal, "SupportState::restore: marks of another grid");
  present_ = m.present;
  supported_ = m.supported;
  for (size_t sl = 0; sl < ok_.size(); ++sl) ok_[sl] = present_[sl] && supported_[sl];
  num_unsupported_ = m.num_unsupported;
  evaluations_ = m.evaluations;
  log_.clear();
  heap_.clear();
}

int32_t SupportState::slot(const Face& f) const {
  if (f.axis < 0 || f.axis > 2) return -1;
  const int32_t id = grid_->find(f.v);
  if (id < 0 || nbr_[size_t(id)][2 * f.axis] < 0) return -1;
  return 3 * id + f.axis;
}

int32_t SupportState::trackedSlot(const Face& f) const {
  if (f.axis < 0 || f.axis > 2) return -1;
  const int32_t up = grid_->find(f.v);
  if (up >= 0) return 3 * up + f.axis;
  Ijk below = f.v;
  below[f.axis] -= 1;
  const int32_t dn = grid_->find(below);
  return dn >= 0 ? int32_t(3 * grid_->size()) + 3 * dn + f.axis : -1;
}

Face SupportState::face(int32_t sl) const {
  const int32_t n3 = int32_t(3 * grid_->size());
  if (sl < n3) return Face{int(sl % 3), grid_->cells[size_t(sl / 3)]};
  const int a = int((sl - n3) % 3);
  Face f{a, grid_->cells[size_t((sl - n3) / 3)]};
  f.v[a] += 1;
  return f;
}

int32_t SupportState::slotBetween(int32_t c0, int32_t c1) const {
  for (int a = 0; a < 3; ++a) {
    if (nbr_[size_t(c0)][2 * a + 1] == c1) return 3 * c1 + a;
    if (nbr_[size_t(c0)][2 * a] == c1) return 3 * c0 + a;
  }
  return -1;
}

bool SupportState::evalSupported(int32_t sl) const {
  const auto& h = holders_[size_t(sl)];
  const auto ok = [this](int32_t x) {
    return x < 0 || ok_[size_t(x)] != 0;
  };
  return (ok(h[0]) || ok(h[1])) && (ok(h[2]) || ok(h[3]));
}

void SupportState::pushDependents(int32_t sl) {
  for (const int32_t s2 : dependents_[size_t(sl)]) {
    if (s2 < 0 || queued_[size_t(s2)] == stamp_) continue;
    queued_[size_t(s2)] = stamp_;
    heap_.emplace_back(level_[size_t(s2)], s2);
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
  }
}

void SupportState::setSupported(int32_t sl, bool value) {
  log_.push_back(Change{sl, present_[size_t(sl)], supported_[size_t(sl)]});
  if (present_[size_t(sl)]) num_unsupported_ += value ? -1 : 1;
  supported_[size_t(sl)] = value;
  ok_[size_t(sl)] = present_[size_t(sl)] && value;
}

bool SupportState::propagate(bool stop_on_new_unsupported) {
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), std::greater<>());
    const int32_t sl = heap_.back().second;
    heap_.pop_back();
    ++evaluations_;
    const bool now = evalSupported(sl);
    if (now == bool(supported_[size_t(sl)])) continue;
    setSupported(sl, now);
    if (!present_[size_t(sl)]) continue;  // ok = present && supported stays false
    if (!now && stop_on_new_unsupported) {
      heap_.clear();
      return false;
    }
    pushDependents(sl);
  }
  return true;
}

void SupportState::checkInterior(const std::vector<int32_t>& slots) const {
  for (const int32_t sl : slots) {
    if (sl < 0 || size_t(sl) >= kind_.size() || kind_[size_t(sl)] != kInterior)
      throwError(ErrorCode::kInternal,
                 "SupportState: slot " + std::to_string(sl) + " is not an interior face");
  }
}

void SupportState::beginRecord() {
  log_.clear();
  log_unsupported_ = num_unsupported_;
  if (++stamp_ == 0) {
    std::fill(queued_.begin(), queued_.end(), 0);
    stamp_ = 1;
  }
  heap_.clear();
}

bool SupportState::setPresent(const std::vector<int32_t>& slots, bool value) {
  checkInterior(slots);
  beginRecord();
  for (const int32_t sl : slots) {
    const size_t u = size_t(sl);
    if (bool(present_[u]) == value) continue;
    log_.push_back(Change{sl, present_[u], supported_[u]});
    if (!supported_[u]) num_unsupported_ += value ? 1 : -1;
    present_[u] = value;
    ok_[u] = value && supported_[u];
    if (supported_[u]) pushDependents(sl);  // ok changed
  }
  propagate(false);
  return allSupported();
}

bool SupportState::tryOpen(const std::vector<int32_t>& slots) {
  checkInterior(slots);
  beginRecord();
  for (const int32_t sl : slots) {
    const size_t u = size_t(sl);
    if (!present_[u]) continue;
    log_.push_back(Change{sl, present_[u], supported_[u]});
    if (!supported_[u]) --num_unsupported_;
    present_[u] = 0;
    ok_[u] = 0;
    if (supported_[u]) pushDependents(sl);
  }
  if (propagate(true)) return true;
  undo();
  return false;
}

bool SupportState::canOpen(int32_t slot) {
  const size_t u = size_t(slot);
  // Absent (nothing changes) or present but unsupported (ok already false): tryOpen does not
  // touch the dependents.
  if (!present_[u] || !supported_[u]) return true;
  // Evaluated as tryOpen does, with the slot's ok flag cleared for the duration.
  ok_[u] = 0;
  bool can = true;
  for (const int32_t d : dependents_[u]) {
    if (d < 0) continue;
    ++evaluations_;
    if (!evalSupported(d) && supported_[size_t(d)] && present_[size_t(d)]) {
      can = false;
      break;
    }
  }
  ok_[u] = 1;  // present and supported
  return can;
}

void SupportState::undo() {
  for (auto it = log_.rbegin(); it != log_.rend(); ++it) {
    present_[size_t(it->slot)] = it->present;
    supported_[size_t(it->slot)] = it->supported;
    ok_[size_t(it->slot)] = it->present && it->supported;
  }
  if (!log_.empty()) num_unsupported_ = log_unsupported_;
  log_.clear();
}

std::vector<Face> SupportState::unsupportedFaces() const {
  std::vector<Face> out;
  for (size_t sl = 0; sl < present_.size(); ++sl)
    if (present_[sl] && !supported_[sl]) out.push_back(face(int32_t(sl)));
  std::sort(out.begin(), out.end(), faceLess);
  return out;
}

// Slots per parallel block of the whole-state scans below.
constexpr size_t kSlotBlock = size_t(1) << 16;

std::vector<Face> SupportState::absentFaces() const {
  // Collected per block of slots in parallel and concatenated in block order: slot order.
  const size_t n3 = 3 * grid_->size();
  std::vector<std::vector<Face>> part(numBlocks(n3, kSlotBlock));
  forEachBlock(n3, kSlotBlock, [&](size_t begin, size_t end, size_t b) {
    for (size_t sl = begin; sl < end; ++sl)
      if (kind_[sl] == kInterior && !present_[sl]) part[b].push_back(face(int32_t(sl)));
  });
  size_t total = 0;
  for (const auto& p : part) total += p.size();
  std::vector<Face> out;
  out.reserve(total);
  for (const auto& p : part) out.insert(out.end(), p.begin(), p.end());
  sortFacesByLevel(&out);  // slot order = (i, j, k, axis)
  return out;
}

void SupportState::applyOpenings(Structure* s) const {
  if (!s || s->grid.get() != grid_ || s->off.size() != grid_->size())
    throwError(ErrorCode::kInternal, "SupportState::applyOpenings: structure of another grid");
  // In parallel: each (cell, side) entry is written by one slot only (its face), so blocks
  // never write the same double.
  forEachBlock(3 * grid_->size(), kSlotBlock, [&](size_t begin, size_t end, size_t) {
    for (size_t sl = begin; sl < end; ++sl) {
      if (kind_[sl] != kInterior || present_[sl]) continue;
      const size_t c = sl / 3;
      const int a = int(sl % 3);
      const int32_t below = nbr_[c][2 * a];
      s->off[c][2 * a] = 0.0;
      s->off[size_t(below)][2 * a + 1] = 0.0;
    }
  });
}

}  // namespace sfcarve
