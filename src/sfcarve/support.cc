#include "sfcarve/support.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <functional>
#include <string>

#include "sfcarve/error.h"

namespace sfcarve {

bool faceLess(const Face& a, const Face& b) {
  const int sa = a.v.sum(), sb = b.v.sum();
  if (sa != sb) return sa < sb;
  for (int d = 0; d < 3; ++d)
    if (a.v[d] != b.v[d]) return a.v[d] < b.v[d];
  return a.axis < b.axis;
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

  // Every face touching at least one carvable cell: F_a(c) and F_a(c + e_a) for each cell c.
  std::vector<Face> faces;
  faces.reserve(g.size() * 6);
  for (const Ijk& c : g.cells) {
    for (int a = 0; a < 3; ++a) {
      faces.push_back(Face{a, c});
      faces.push_back(Face{a, Ijk(c + unit(a))});
    }
  }
  std::sort(faces.begin(), faces.end(), faceLess);
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());

  // ok[n]: face n is present and supported. Faces not in `faces` are the shell: ok.
  std::vector<uint8_t> ok(faces.size(), 0);
  const auto okOf = [&](const Face& f) {
    const auto it = std::lower_bound(faces.begin(), faces.end(), f, faceLess);
    if (it == faces.end() || *it != f) return true;
    return ok[size_t(it - faces.begin())] != 0;
  };

  bool all = true;
  for (size_t n = 0; n < faces.size(); ++n) {  // increasing i+j+k: holders come first
    const Face& f = faces[n];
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
    if (present && !supported) {
      all = false;
      if (unsupported) unsupported->push_back(f);
    }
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
  // The tables below are filled in parallel: every entry is a function of the grid (and of
  // s for presence) alone, so the result does not depend on the thread count.
  nbr_.resize(n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
    for (size_t c = r.begin(); c != r.end(); ++c) {
      const Ijk& p = g.cells[c];
      for (int a = 0; a < 3; ++a) {
        Ijk q = p;
        q[a] -= 1;
        nbr_[c][2 * a] = g.find(q);
        q[a] += 2;
        nbr_[c][2 * a + 1] = g.find(q);
      }
    }
  });
  const size_t ns = 6 * n;
  kind_.assign(ns, kUnused);
  level_.assign(ns, 0);
  present_.assign(ns, 0);
  supported_.assign(ns, 1);
  queued_.assign(ns, 0);
  holders_.assign(ns, {-1, -1, -1, -1});
  dependents_.assign(ns, {-1, -1, -1, -1});
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
    for (size_t c = r.begin(); c != r.end(); ++c) {
      for (int a = 0; a < 3; ++a) {
        const size_t lo = 3 * c + size_t(a), hi = 3 * n + 3 * c + size_t(a);
        const int lvl = g.cells[c].sum();
        level_[lo] = lvl;      // F_a(cell c)
        level_[hi] = lvl + 1;  // F_a(cell c + e_a)
        if (nbr_[c][2 * a] >= 0) {
          kind_[lo] = kInterior;
          present_[lo] = s.faceMaterial(a, g.cells[c]) > 0.0;
        } else {
          kind_[lo] = kBoundary;
          present_[lo] = 1;
        }
        if (nbr_[c][2 * a + 1] < 0) {
          kind_[hi] = kBoundary;
          present_[hi] = 1;
        }
      }
    }
  });
  // Holder and dependent tables, by lattice arithmetic on canonical slots.
  const auto slotAt = [&](int a, const Ijk& v) -> int32_t {
    const int32_t up = g.find(v);
    if (up >= 0) return 3 * up + a;
    Ijk below = v;
    below[a] -= 1;
    const int32_t dn = g.find(below);
    return dn >= 0 ? int32_t(3 * n) + 3 * dn + a : -1;
  };
  const auto unit = [](int axis) {
    Ijk e = Ijk::Zero();
    e[axis] = 1;
    return e;
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ns, 4096),
                    [&](const tbb::blocked_range<size_t>& r) {
    for (size_t sl = r.begin(); sl != r.end(); ++sl) {
      if (kind_[sl] == kUnused) continue;
      const Face f = face(int32_t(sl));
      const int a = f.axis;
      for (int t = 0; t < 2; ++t) {
        const int b = (a + 1 + t) % 3, cc = 3 - a - b;  // edge (v, e_b)
        holders_[sl][size_t(2 * t)] = slotAt(a, Ijk(f.v - unit(cc)));
        holders_[sl][size_t(2 * t + 1)] = slotAt(cc, Ijk(f.v - unit(a)));
        // F_a(v) holds F_a(v + e_y) and F_y(v + e_y), y != a (here y = b).
        dependents_[sl][size_t(2 * t)] = slotAt(a, Ijk(f.v + unit(b)));
        dependents_[sl][size_t(2 * t + 1)] = slotAt(b, Ijk(f.v + unit(b)));
      }
    }
  });

  // Slots by level (counting sort), then one pass.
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
  std::vector<int32_t>& order = by_level_;
  for (size_t sl = 0; sl < ns; ++sl)
    if (kind_[sl] != kUnused) order[size_t(count[size_t(level_[sl] - min_level)]++)] = int32_t(sl);
  // In level order (holders are one level below): one serial pass.
  for (const int32_t sl : order) {
    supported_[size_t(sl)] = evalSupported(sl);
    if (present_[size_t(sl)] && !supported_[size_t(sl)]) ++num_unsupported_;
  }
}

void SupportState::restore(const Marks& m) {
  if (m.present.size() != present_.size() || m.supported.size() != supported_.size())
    throwError(ErrorCode::kInternal, "SupportState::restore: marks of another grid");
  present_ = m.present;
  supported_ = m.supported;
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
    return x < 0 || (present_[size_t(x)] && supported_[size_t(x)]);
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
    if (supported_[u]) pushDependents(sl);
  }
  if (propagate(true)) return true;
  undo();
  return false;
}

void SupportState::undo() {
  for (auto it = log_.rbegin(); it != log_.rend(); ++it) {
    present_[size_t(it->slot)] = it->present;
    supported_[size_t(it->slot)] = it->supported;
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

void SupportState::applyOpenings(Structure* s) const {
  if (!s || s->grid.get() != grid_ || s->off.size() != grid_->size())
    throwError(ErrorCode::kInternal, "SupportState::applyOpenings: structure of another grid");
  for (size_t sl = 0; sl < 3 * grid_->size(); ++sl) {
    if (kind_[sl] != kInterior || present_[sl]) continue;
    const size_t c = sl / 3;
    const int a = int(sl % 3);
    const int32_t below = nbr_[c][2 * a];
    s->off[c][2 * a] = 0.0;
    s->off[size_t(below)][2 * a + 1] = 0.0;
  }
}

}  // namespace sfcarve
