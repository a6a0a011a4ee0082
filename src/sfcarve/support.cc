#include "sfcarve/support.h"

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
    bool supported = true;
    for (int t = 0; t < 2 && supported; ++t) {
      // Lower edge (v, e_b); cc is the remaining axis.
      const int b = (a + 1 + t) % 3;
      const int cc = 3 - a - b;
      const Ijk ea = unit(a), ec = unit(cc);
      // The four cells around edge (v, e_b): v + x e_a + y e_c, x, y in {-1, 0}.
      const bool grounded = !g.carvable(v) || !g.carvable(Ijk(v - ea)) ||
                            !g.carvable(Ijk(v - ec)) || !g.carvable(Ijk(v - ea - ec));
      if (grounded) continue;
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
  nbr_.resize(n);
  level_.resize(n);
  int min_level = 0, max_level = 0;
  for (size_t c = 0; c < n; ++c) {
    const Ijk& p = g.cells[c];
    for (int a = 0; a < 3; ++a) {
      Ijk q = p;
      q[a] -= 1;
      nbr_[c][2 * a] = g.find(q);
      q[a] += 2;
      nbr_[c][2 * a + 1] = g.find(q);
    }
    level_[c] = p.sum();
    if (c == 0 || level_[c] < min_level) min_level = level_[c];
    if (c == 0 || level_[c] > max_level) max_level = level_[c];
  }
  present_.assign(3 * n, 0);
  supported_.assign(3 * n, 1);
  queued_.assign(3 * n, 0);
  for (size_t c = 0; c < n; ++c)
    for (int a = 0; a < 3; ++a)
      if (nbr_[c][2 * a] >= 0) present_[3 * c + a] = s.faceMaterial(a, g.cells[c]) > 0.0;

  // Cells by level (counting sort), then one pass.
  std::vector<int32_t> count(size_t(max_level - min_level) + 2, 0);
  for (size_t c = 0; c < n; ++c) ++count[size_t(level_[c] - min_level) + 1];
  for (size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
  std::vector<int32_t> order(n);
  for (size_t c = 0; c < n; ++c) order[size_t(count[size_t(level_[c] - min_level)]++)] = int32_t(c);
  for (const int32_t c : order) {
    for (int a = 0; a < 3; ++a) {
      const int32_t sl = 3 * c + a;
      if (nbr_[size_t(c)][2 * a] < 0) continue;
      supported_[size_t(sl)] = evalSupported(sl);
      if (present_[size_t(sl)] && !supported_[size_t(sl)]) ++num_unsupported_;
    }
  }
}

int32_t SupportState::slot(const Face& f) const {
  if (f.axis < 0 || f.axis > 2) return -1;
  const int32_t id = grid_->find(f.v);
  if (id < 0 || nbr_[size_t(id)][2 * f.axis] < 0) return -1;
  return 3 * id + f.axis;
}

Face SupportState::face(int32_t sl) const {
  return Face{int(sl % 3), grid_->cells[size_t(sl / 3)]};
}

int32_t SupportState::slotBetween(int32_t c0, int32_t c1) const {
  for (int a = 0; a < 3; ++a) {
    if (nbr_[size_t(c0)][2 * a + 1] == c1) return 3 * c1 + a;
    if (nbr_[size_t(c0)][2 * a] == c1) return 3 * c0 + a;
  }
  return -1;
}

bool SupportState::evalSupported(int32_t sl) const {
  const int32_t c = sl / 3;
  const int a = int(sl % 3);
  const int32_t below = nbr_[size_t(c)][2 * a];  // C(v - e_a), carvable for interior faces
  for (int t = 0; t < 2; ++t) {
    const int b = (a + 1 + t) % 3;
    const int cc = 3 - a - b;  // edge (v, e_b); holders F_a(v - e_cc) and F_cc(v - e_a)
    const int32_t vm = nbr_[size_t(c)][2 * cc];
    if (vm < 0) continue;  // grounded
    const int32_t bm = nbr_[size_t(below)][2 * cc];
    if (bm < 0) continue;  // grounded
    const size_t h1 = size_t(3 * vm + a), h2 = size_t(3 * below + cc);
    if (!((present_[h1] && supported_[h1]) || (present_[h2] && supported_[h2]))) return false;
  }
  return true;
}

void SupportState::pushDependents(int32_t sl) {
  // F_x(w) holds F_x(w + e_y) and F_y(w + e_y) for y != x.
  const int32_t w = sl / 3;
  const int x = int(sl % 3);
  const auto push = [this](int32_t s2, int32_t level) {
    if (queued_[size_t(s2)] == stamp_) return;
    queued_[size_t(s2)] = stamp_;
    heap_.emplace_back(level, s2);
    std::push_heap(heap_.begin(), heap_.end(), std::greater<>());
  };
  for (int y = 0; y < 3; ++y) {
    if (y == x) continue;
    const int32_t u = nbr_[size_t(w)][2 * y + 1];
    if (u < 0) continue;
    if (nbr_[size_t(u)][2 * x] >= 0) push(3 * u + x, level_[size_t(u)]);
    push(3 * u + y, level_[size_t(u)]);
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

static void checkSlots(const std::vector<int32_t>& slots, const std::vector<uint8_t>& present,
                       const std::vector<std::array<int32_t, 6>>& nbr) {
  for (const int32_t sl : slots) {
    if (sl < 0 || size_t(sl) >= present.size() || nbr[size_t(sl / 3)][2 * (sl % 3)] < 0)
      throwError(ErrorCode::kInternal,
                 "SupportState: slot " + std::to_string(sl) + " is not an interior face");
  }
}

bool SupportState::setPresent(const std::vector<int32_t>& slots, bool value) {
  checkSlots(slots, present_, nbr_);
  log_.clear();
  log_unsupported_ = num_unsupported_;
  if (++stamp_ == 0) {
    std::fill(queued_.begin(), queued_.end(), 0);
    stamp_ = 1;
  }
  heap_.clear();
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
  checkSlots(slots, present_, nbr_);
  log_.clear();
  log_unsupported_ = num_unsupported_;
  if (++stamp_ == 0) {
    std::fill(queued_.begin(), queued_.end(), 0);
    stamp_ = 1;
  }
  heap_.clear();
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
  for (size_t sl = 0; sl < present_.size(); ++sl) {
    const size_t c = sl / 3;
    const int a = int(sl % 3);
    const int32_t below = nbr_[c][2 * a];
    if (below < 0 || present_[sl]) continue;
    s->off[c][2 * a] = 0.0;
    s->off[size_t(below)][2 * a + 1] = 0.0;
  }
}

}  // namespace sfcarve
