#include "sfcarve/optimize/refine.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>

#include "sfcarve/core/error.h"
#include "sfcarve/lattice/integrals.h"
#include "sfcarve/optimize/detail/refine_search.h"
#include "sfcarve/lattice/support.h"

namespace sfcarve {

const char* refineMoveName(RefineMove m) {
  switch (m) {
    case RefineMove::kOpenFace: return "open_face";
    case RefineMove::kCloseFace: return "close_face";
    case RefineMove::kSolidify: return "solidify";
    case RefineMove::kHollow: return "hollow";
    case RefineMove::kThinWall: return "thin_wall";
  }
  return "unknown";
}

bool RefineOptions::IsValid(std::string* error) const {
  auto fail = [&](const char* m) {
    if (error) *error = m;
    return false;
  };
  if (!(tau_min > 0.0 && tau_min <= 0.5)) return fail("refine: tau_min must be in (0, 0.5]");
  if (!(min_void_width >= 0.0) || !std::isfinite(min_void_width))
    return fail("refine: min_void_width must be >= 0 lattice units");
  if (max_passes < 1) return fail("refine: max_passes must be >= 1");
  if (compound_rounds < 0) return fail("refine: compound_rounds must be >= 0");
  if (!(local_fraction >= 0.0 && local_fraction <= 1.0))
    return fail("refine: local_fraction must be in [0, 1]");
  if (!(near_repeat_fraction >= 0.0 && near_repeat_fraction < 1.0))
    return fail("refine: near_repeat_fraction must be in [0, 1)");
  return true;
}

namespace refine_internal {

Refiner::Refiner(const Moments& body, const Objective& objective, Structure* s,
                 const RefineOptions& o)
    : s_(*s), g_(*s->grid), st_(*s), opt_(o), objective_(objective) {
  ref_ = objective.referencePoint(body);
  body_ref_ = shiftMoments(body, Eigen::Vector3d::Zero(), ref_);
  tau_min_ = o.tau_min;
  w_req_ = std::min(o.min_void_width, 1.0 - 2.0 * o.tau_min) - 1e-12;
  refused_.assign(3 * g_.size(), 0);
  dirty_.assign(g_.size(), 0);
  computeBoxes();
}

void Refiner::computeBoxes() {
  box_.allocate(g_.size());  // first touched by the blocks below (FirstTouchArray)
  tbb::parallel_for(tbb::blocked_range<size_t>(0, g_.size(), 4096),
                    [&](const tbb::blocked_range<size_t>& rg) {
    for (size_t c = rg.begin(); c != rg.end(); ++c)
      box_.set(c, opt_.print.solid() ? boxOf(int32_t(c), s_.off[c])
                                     : cellRemoved(int32_t(c), nullptr));  // print_model.h
  });
}

int64_t Refiner::pass(RefineResult* r, bool full) {
  recomputeTotal();
  const size_t n = g_.size();
  // The cells to score: all, or the dirty ones in increasing id.
  std::vector<int32_t> cells;
  if (!full) {
    cells = dirty_list_;
    std::sort(cells.begin(), cells.end());
  }
  clearDirty();
  local_ok_ = true;
  const size_t m = full ? n : cells.size();
  if (full)
    ++r->full_passes;
  else
    ++r->local_passes;
  r->cells_scored += int64_t(m);
  // Improving moves per block of cells (only those are stored), concatenated in block order.
  constexpr size_t kBlock = 2048;
  std::vector<std::vector<Move>> cand((m + kBlock - 1) / kBlock);
  const double e0 = energy_;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, cand.size(), 1),
                    [&](const tbb::blocked_range<size_t>& rg) {
    Change ch;
    for (size_t b = rg.begin(); b != rg.end(); ++b) {
      std::vector<Move>& out = cand[b];
      for (size_t i = b * kBlock; i < std::min(m, (b + 1) * kBlock); ++i) {
        const int32_t c = full ? int32_t(i) : cells[i];
        for (int kind = 0; kind < kNumRefineMoves; ++kind) {
          if (!opt_.moves[size_t(kind)]) continue;
          const int nargs = kind == int(RefineMove::kOpenFace) ||
                                    kind == int(RefineMove::kCloseFace)
                                ? 3
                                : kind == int(RefineMove::kThinWall) ? 6 : 1;
          for (int a = 0; a < nargs; ++a) {
            const Move mv{0.0, c, uint8_t(kind), uint8_t(a)};
            if (!build(mv, &ch)) continue;
            const double e = energyAfter(ch);
            if (e < e0 - kRelTol * std::abs(e0)) out.push_back(Move{e, mv.cell, mv.kind, mv.arg});
          }
        }
      }
    }
  });
  sorted_.clear();
  for (std::vector<Move>& v : cand) {
    sorted_.insert(sorted_.end(), v.begin(), v.end());
    std::vector<Move>().swap(v);
  }
  // Best first. `worse` is a total order on distinct moves: the apply order below does not
  // depend on the order the candidates were collected in (nor on the thread count). The moves
  // an accepted one makes possible (pushFollowUps) go to a heap by the same order, and each
  // step takes the better of the two fronts: the same sequence as one heap of all of them.
  tbb::parallel_sort(sorted_.begin(), sorted_.end(),
                     [](const Move& a, const Move& b) { return worse(b, a); });
  heap_.clear();
  size_t next = 0;
  int64_t accepted = 0;
  Change ch;
  while (next < sorted_.size() || !heap_.empty()) {
    Move m;
    if (heap_.empty() || (next < sorted_.size() && worse(heap_.front(), sorted_[next]))) {
      m = sorted_[next++];
    } else {
      std::pop_heap(heap_.begin(), heap_.end(), worse);
      m = heap_.back();
      heap_.pop_back();
    }
    if (!build(m, &ch)) continue;  // no longer applicable
    const size_t kind = m.kind;
    ++r->tried[kind];
    const double e = energyAfter(ch);
    if (!(e < energy_ - kRelTol * std::abs(energy_))) continue;
    // canOpen first: the same answer as tryOpen without its log and undo on a refusal (most
    // improving openings are refused).
    if (ch.open_slot >= 0 && (!st_.canOpen(ch.open_slot) || !st_.tryOpen({ch.open_slot}))) {
      ++r->refused_support[kind];
      refused_[size_t(ch.open_slot)] = 1;
      continue;
    }
    if (ch.nclose > 0) {
      std::vector<int32_t> sl(ch.close_slots.begin(), ch.close_slots.begin() + ch.nclose);
      if (!st_.setPresent(sl, true)) {
        st_.undo();
        ++r->refused_support[kind];
        continue;
      }
      // Closing adds support anywhere above: every refused opening may be possible again.
      std::fill(refused_.begin(), refused_.end(), 0);
      local_ok_ = false;
    }
    commit(ch);
    energy_ = e;
    ++r->accepted[kind];
    ++accepted;
    pushFollowUps(ch);
  }
  return accepted;
}

void Refiner::restore(const Snapshot& sn) {
  s_.off = sn.off;
  computeBoxes();
  st_.restore(sn.st);
  recomputeTotal();
  std::fill(refused_.begin(), refused_.end(), 0);
  local_ok_ = false;
}

void Refiner::markDirty(int32_t c) {
  const auto mark = [&](int32_t x) {
    if (x < 0 || dirty_[size_t(x)]) return;
    dirty_[size_t(x)] = 1;
    dirty_list_.push_back(x);
  };
  mark(c);
  for (const int32_t d : st_.neighbors(c)) {
    mark(d);
    // Under a print model a move's energy reads the offsets of its cells' neighbours too.
    if (d >= 0 && !opt_.print.solid())
      for (const int32_t e : st_.neighbors(d)) mark(e);
  }
}

void Refiner::clearDirty() {
  for (const int32_t c : dirty_list_) dirty_[size_t(c)] = 0;
  dirty_list_.clear();
}

double Refiner::currentEnergy() {
  recomputeTotal();
  return energy_;
}

Moments Refiner::boxOf(int32_t c, const FaceOffsets& o) const {
  return hollowBoxMoments(g_.geom, g_.cells[size_t(c)], o, ref_);
}

Moments Refiner::cellRemoved(int32_t c, const Change* ch) const {
  auto offsets = [&](int32_t id) -> const FaceOffsets& {
    if (ch)
      for (int i = 0; i < ch->n; ++i)
        if (ch->cell[size_t(i)] == id) return ch->off[size_t(i)];
    return s_.off[size_t(id)];
  };
  std::array<const FaceOffsets*, 6> nb{};
  const auto& ids = st_.neighbors(c);
  for (int k = 0; k < 6; ++k)
    nb[size_t(k)] = ids[size_t(k)] >= 0 ? &offsets(ids[size_t(k)]) : nullptr;
  return removedMoments(g_.geom, g_.cells[size_t(c)], offsets(c), nb, opt_.print, ref_);
}

int Refiner::affected(const Change& ch, std::array<int32_t, 49>* out) const {
  int n = 0;
  for (int i = 0; i < ch.n; ++i) {
    const int32_t c = ch.cell[size_t(i)];
    (*out)[size_t(n++)] = c;
    for (const int32_t d : st_.neighbors(c))
      if (d >= 0) (*out)[size_t(n++)] = d;
  }
  std::sort(out->begin(), out->begin() + n);
  return int(std::unique(out->begin(), out->begin() + n) - out->begin());
}

void Refiner::pushIfImproving(const Move& m) {
  if (!opt_.moves[m.kind]) return;
  Change ch;
  if (!build(m, &ch)) return;
  const double e = energyAfter(ch);
  if (!(e < energy_ - kRelTol * std::abs(energy_))) return;
  heap_.push_back(Move{e, m.cell, m.kind, m.arg});
  std::push_heap(heap_.begin(), heap_.end(), worse);
}

void Refiner::pushFollowUps(const Change& ch) {
  const uint8_t open = uint8_t(RefineMove::kOpenFace);
  for (int i = 0; i < ch.n; ++i) {
    const int32_t c = ch.cell[size_t(i)];
    const auto& nb = st_.neighbors(c);
    for (int a = 0; a < 3; ++a) {
      pushIfImproving(Move{0.0, c, open, uint8_t(a)});
      if (nb[size_t(2 * a + 1)] >= 0) {
        pushIfImproving(Move{0.0, nb[size_t(2 * a + 1)], open, uint8_t(a)});
      }
    }
  }
  if (ch.open_slot >= 0) {
    // Holders of the lower edges of F_a(v): F_a(v - e_x) and F_x(v - e_a), x != a.
    const Face f = st_.face(ch.open_slot);
    for (int x = 0; x < 3; ++x) {
      if (x == f.axis) continue;
      Ijk p = f.v, q = f.v;
      p[x] -= 1;
      q[f.axis] -= 1;
      for (const Face& h : {Face{f.axis, p}, Face{x, q}}) {
        const int32_t sl = st_.slot(h);
        if (sl < 0) continue;
        refused_[size_t(sl)] = 0;  // the face it held (maybe the reason) is gone
        markDirty(sl / 3);
        pushIfImproving(Move{0.0, sl / 3, open, uint8_t(sl % 3)});
      }
    }
  }
}

bool Refiner::widthOk(const FaceOffsets& o) const {
  if (!hollow(o)) return true;
  for (int a = 0; a < 3; ++a)
    if (1.0 - o[2 * a] - o[2 * a + 1] < w_req_) return false;
  return true;
}

double Refiner::energyOf(const Moments& m) const { return energyAbout(m, ref_, objective_); }

double Refiner::firstMomentEnergy(double v, const Eigen::Vector3d& p) const {
  Moments m;
  m.v = v;
  m.p = p;
  return energyAbout(m, ref_, objective_);
}

void Refiner::recomputeTotal() {
  Moments voids;
  for (const Moments& b : box_) voids += b;
  total_ = body_ref_ - voids;
  energy_ = energyOf(total_);
}

double Refiner::energyAfter(const Change& ch) const {
  if (opt_.print.solid() && !objective_.usesSecondMoments()) {
    // The objective reads v and p only: the same sums on those (the same bits as below)
    // without the second moments.
    double v = total_.v;
    Eigen::Vector3d p = total_.p;
    for (int i = 0; i < ch.n; ++i) {
      const int32_t c = ch.cell[size_t(i)];
      const Moments& b = box_[size_t(c)];
      v += b.v;
      p += b.p;
      double nv;
      Eigen::Vector3d np;
      hollowBoxFirstMoments(g_.geom, g_.cells[size_t(c)], ch.off[size_t(i)], ref_, &nv, &np);
      v -= nv;
      p -= np;
    }
    return firstMomentEnergy(v, p);
  }
  Moments m = total_;
  if (!opt_.print.solid()) {
    std::array<int32_t, 49> aff;
    const int na = affected(ch, &aff);
    for (int i = 0; i < na; ++i) {
      m += box_[size_t(aff[size_t(i)])];
      m -= cellRemoved(aff[size_t(i)], &ch);
    }
    return energyOf(m);
  }
  for (int i = 0; i < ch.n; ++i) {
    m += box_[size_t(ch.cell[size_t(i)])];
    m -= boxOf(ch.cell[size_t(i)], ch.off[size_t(i)]);
  }
  return energyOf(m);
}

void Refiner::commit(const Change& ch) {
  for (int i = 0; i < ch.n; ++i) markDirty(ch.cell[size_t(i)]);
  if (!opt_.print.solid()) {
    std::array<int32_t, 49> aff;
    const int na = affected(ch, &aff);
    for (int i = 0; i < ch.n; ++i) s_.off[size_t(ch.cell[size_t(i)])] = ch.off[size_t(i)];
    for (int i = 0; i < na; ++i) {
      const size_t c = size_t(aff[size_t(i)]);
      const Moments nb = cellRemoved(int32_t(c), nullptr);
      total_ += box_[c];
      total_ -= nb;
      box_[c] = nb;
    }
    return;
  }
  for (int i = 0; i < ch.n; ++i) {
    const size_t c = size_t(ch.cell[size_t(i)]);
    const Moments nb = boxOf(int32_t(c), ch.off[size_t(i)]);
    total_ += box_[c];
    total_ -= nb;
    box_[c] = nb;
    s_.off[c] = ch.off[size_t(i)];
  }
}

void Refiner::add(Change* ch, int32_t c, const FaceOffsets& o) const {
  ch->cell[size_t(ch->n)] = c;
  ch->off[size_t(ch->n)] = o;
  ++ch->n;
}

bool Refiner::build(const Move& m, Change* ch) const {
  // Only the counts: entries past n / nclose are never read (cheaper than zeroing ~400 B for
  // each of the 14 candidates of every cell in a full pass).
  ch->n = 0;
  ch->open_slot = -1;
  ch->nclose = 0;
  const int32_t c = m.cell;
  const FaceOffsets& o = s_.off[size_t(c)];
  const auto& nb = st_.neighbors(c);
  switch (RefineMove(m.kind)) {
    case RefineMove::kOpenFace: {
      const int a = m.arg;
      const int32_t d = nb[size_t(2 * a)];
      if (d < 0) return false;
      const int32_t sl = 3 * c + a;
      if (refused_[size_t(sl)] || !st_.present(sl) || !hollow(o) || !hollow(s_.off[size_t(d)]))
        return false;
      FaceOffsets oc = o, od = s_.off[size_t(d)];
      oc[size_t(2 * a)] = 0.0;
      od[size_t(2 * a + 1)] = 0.0;
      if (!widthOk(oc) || !widthOk(od)) return false;
      add(ch, c, oc);
      add(ch, d, od);
      ch->open_slot = sl;
      return true;
    }
    case RefineMove::kCloseFace: {
      const int a = m.arg;
      const int32_t d = nb[size_t(2 * a)];
      if (d < 0) return false;
      const int32_t sl = 3 * c + a;
      if (st_.present(sl)) return false;
      FaceOffsets oc = o, od = s_.off[size_t(d)];
      oc[size_t(2 * a)] = tau_min_;
      od[size_t(2 * a + 1)] = tau_min_;
      if (!widthOk(oc) || !widthOk(od)) return false;
      add(ch, c, oc);
      add(ch, d, od);
      ch->close_slots[size_t(ch->nclose++)] = sl;
      return true;
    }
    case RefineMove::kSolidify: {
      if (!hollow(o)) return false;
      FaceOffsets oc;
      oc.fill(0.5);
      add(ch, c, oc);
      for (int k = 0; k < 6; ++k) {
        const int32_t d = nb[size_t(k)];
        if (d < 0) continue;
        const int a = k / 2;
        const int32_t sl = (k & 1) ? 3 * d + a : 3 * c + a;
        if (st_.present(sl)) continue;
        FaceOffsets od = s_.off[size_t(d)];
        od[size_t(k ^ 1)] = tau_min_;
        if (!widthOk(od)) return false;
        add(ch, d, od);
        ch->close_slots[size_t(ch->nclose++)] = sl;
      }
      return true;
    }
    case RefineMove::kHollow: {
      if (hollow(o)) return false;
      FaceOffsets oc;
      oc.fill(tau_min_);
      if (!widthOk(oc) || !hollow(oc)) return false;
      add(ch, c, oc);
      return true;
    }
    case RefineMove::kThinWall: {
      const int k = m.arg;
      if (!hollow(o) || !(o[size_t(k)] > tau_min_ * (1.0 + 1e-12))) return false;
      FaceOffsets oc = o;
      oc[size_t(k)] = tau_min_;
      if (!widthOk(oc)) return false;
      add(ch, c, oc);
      return true;
    }
  }
  return false;
}

}  // namespace refine_internal

using refine_internal::kRelTol;
using refine_internal::Refiner;

namespace {

// Everything a compound round's result depends on besides the input state (RefineHistory).
std::vector<double> historyKey(const Moments& body, const Objective& objective,
                               const Structure& s, const RefineOptions& o) {
  std::vector<double> k = {body.v, o.tau_min, o.min_void_width, double(o.max_passes),
                           double(o.local_passes), o.local_fraction, double(o.compound_rounds),
                           o.near_repeat_fraction,
                           o.print.infill, o.print.wall_lat, o.print.wall_mm,
                           o.print.cap_below_mm, o.print.cap_above_mm,
                           double(s.grid->size())};
  for (int i = 0; i < 3; ++i) {
    k.push_back(body.p[i]);
    for (int j = 0; j < 3; ++j) k.push_back(body.pp(i, j));
  }
  const std::string name = objective.name();
  for (const char ch : name) k.push_back(double(ch));
  for (const double x : objective.key()) k.push_back(x);
  for (const bool m : o.moves) k.push_back(double(m));
  // The grid by identity (its geometry and cells are what the state's offsets refer to).
  const uintptr_t g = reinterpret_cast<uintptr_t>(s.grid.get());
  k.push_back(double(g >> 32));
  k.push_back(double(g & 0xffffffffu));
  return k;
}

// The fewest cells in which `off` differs from one of `kept`, if that is at most `max_cells`;
// else -1.
int64_t nearRepeat(const std::vector<std::vector<FaceOffsets>>& kept,
                   const std::vector<FaceOffsets>& off, size_t max_cells) {
  int64_t best = -1;
  for (const std::vector<FaceOffsets>& k : kept) {
    if (k.size() != off.size()) continue;
    size_t d = 0;
    for (size_t i = 0; i < k.size() && d <= max_cells; ++i) d += k[i] != off[i];
    if (d <= max_cells && (best < 0 || int64_t(d) < best)) best = int64_t(d);
  }
  return best;
}

}  // namespace

RefineResult refine(const Moments& body, const Objective& objective, Structure* s,
                    const RefineOptions& options, RefineHistory* history, const RunContext& run) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throwError(ErrorCode::kBadOptions, why);
  if (!s || !s->grid || s->off.size() != s->grid->size())
    throwError(ErrorCode::kBadInput, "refine: structure without grid or of another grid");
  RefineResult r;
  r.energy_before = energy(body, *s, objective, options.print);
  const Structure original = *s;
  if (history) {
    std::vector<double> key = historyKey(body, objective, *s, options);
    if (key != history->key_) {
      history->key_ = std::move(key);
      history->rejected_.clear();
    }
  }
  {
    Refiner rf(body, objective, s, options);
    if (!rf.supportFree()) throwError(ErrorCode::kBadInput, "refine: input is not support-free");
    WorkMeter meter(run, "refine", "passes", options.max_passes, true);  // run_context.h
    // Single-move passes: a full scan, then local passes over the dirty cells while they
    // accept moves; when one accepts nothing (or a local pass is not possible) the next is a
    // full scan again. Ends when a full scan accepts nothing, or after max_passes full scans.
    const auto greedy = [&] {
      bool full = true;
      int full_done = 0;
      while (full_done < options.max_passes) {
        run.throwIfCancelled();
        ++r.passes;
        if (full) ++full_done;
        const int64_t acc = rf.pass(&r, full);
        if (full) meter.add(1);  // progress: full scans against max_passes
        if (acc == 0 && full) break;
        // Local passes only in the tail (few moves accepted): early passes move the centre of
        // mass far, and picking the best moves globally there is what the quality rests on.
        full = !options.local_passes || acc == 0 || !rf.localPassOk() ||
               double(acc) > options.local_fraction * double(s->grid->size());
      }
    };
    greedy();
    const bool compound = options.moves[size_t(RefineMove::kOpenFace)] &&
                          options.moves[size_t(RefineMove::kCloseFace)];
    for (int round = 0; compound && round < options.compound_rounds; ++round) {
      // This input (or, with near_repeat_fraction, one this close to it) was rejected before.
      const size_t near = size_t(options.near_repeat_fraction * double(s->off.size()));
      const int64_t d = history ? nearRepeat(history->rejected_, s->off, near) : -1;
      if (d >= 0) {
        ++r.compound_skipped;
        r.compound_skipped_cells = d;
        break;
      }
      auto snap = rf.snapshot();
      ++r.compound_tried;
      if (rf.openAllAndRepair(&r)) greedy();
      const double e = rf.currentEnergy();
      if (rf.supportFree() && e < snap.energy - kRelTol * std::abs(snap.energy)) {
        ++r.compound_accepted;
        continue;
      }
      rf.restore(snap);
      if (history) {
        auto& kept = history->rejected_;
        if (kept.size() >= RefineHistory::kMaxKept) kept.erase(kept.begin());
        kept.push_back(snap.off);
      }
      break;
    }
    r.face_evaluations = rf.evaluations();
  }
  for (int k = 0; k < kNumRefineMoves; ++k) {
    r.moves_tried += r.tried[size_t(k)];
    r.moves_accepted += r.accepted[size_t(k)];
  }
  r.energy_after = energy(body, *s, objective, options.print);
  if (r.energy_after > r.energy_before) {  // rounding only; keep the promise
    *s = original;
    r.energy_after = r.energy_before;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

RefineResult refine(const Moments& body, const Objective& objective, DitherResult* d,
                    const RefineOptions& options, RefineHistory* history, const RunContext& run) {
  if (!d) throwError(ErrorCode::kBadInput, "refine: no dithering result");
  RefineResult r = refine(body, objective, &d->structure, options, history, run);
  relabelCavities(d);
  return r;
}

}  // namespace sfcarve
