#include "sfcarve/refine.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <utility>

#include "sfcarve/error.h"
#include "sfcarve/integrals.h"
#include "sfcarve/support.h"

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
  return true;
}

namespace {

constexpr double kRelTol = 1e-13;  // a move must gain more than this fraction of the energy
constexpr int kMaxCandidates = 14;  // per cell: 3 open + 3 close + solidify + hollow + 6 thin

struct Move {
  double energy;  // energy after the move (scored)
  int32_t cell;
  uint8_t kind;  // RefineMove
  uint8_t arg;   // axis (open/close) or side 0..5 (thin)
};

// The offsets a move writes (up to the cell and its six neighbours) and its presence change.
struct Change {
  int n = 0;
  std::array<int32_t, 7> cell{};
  std::array<FaceOffsets, 7> off{};
  int32_t open_slot = -1;
  int nclose = 0;
  std::array<int32_t, 6> close_slots{};
};

class Refiner {
 public:
  Refiner(const Moments& body, const ObjectiveSpec& spec, Structure* s, const RefineOptions& o)
      : s_(*s), g_(*s->grid), st_(*s), opt_(o) {
    spec_ = spec;
    ref_ = spec.goal == Goal::kSpin ? spec.spin_point
                                    : (body.v > 0 ? body.centreOfMass() : Eigen::Vector3d::Zero());
    spec_.target -= ref_.head<2>();
    spec_.spin_point -= ref_;
    body_ref_ = shiftMoments(body, Eigen::Vector3d::Zero(), ref_);
    tau_min_ = o.tau_min;
    w_req_ = std::min(o.min_void_width, 1.0 - 2.0 * o.tau_min) - 1e-12;
    refused_.assign(3 * g_.size(), 0);
    box_.resize(g_.size());
    for (size_t c = 0; c < g_.size(); ++c) box_[c] = boxOf(int32_t(c), s_.off[c]);
  }

  bool supportFree() const { return st_.allSupported(); }
  int64_t evaluations() const { return st_.evaluations(); }

  // One pass; returns the number of accepted moves.
  int64_t pass(RefineResult* r) {
    recomputeTotal();
    const size_t n = g_.size();
    std::vector<Move> cand(n * kMaxCandidates);
    std::vector<uint8_t> count(n, 0);
    const double e0 = energy_;
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256), [&](const tbb::blocked_range<size_t>& rg) {
      Change ch;
      for (size_t c = rg.begin(); c != rg.end(); ++c) {
        uint8_t k = 0;
        for (int kind = 0; kind < kNumRefineMoves; ++kind) {
          if (!opt_.moves[size_t(kind)]) continue;
          const int nargs = kind == int(RefineMove::kOpenFace) || kind == int(RefineMove::kCloseFace)
                                ? 3
                                : kind == int(RefineMove::kThinWall) ? 6 : 1;
          for (int a = 0; a < nargs; ++a) {
            const Move m{0.0, int32_t(c), uint8_t(kind), uint8_t(a)};
            if (!build(m, &ch)) continue;
            const double e = energyAfter(ch);
            if (e < e0 - kRelTol * std::abs(e0)) cand[c * kMaxCandidates + k++] = Move{e, m.cell, m.kind, m.arg};
          }
        }
        count[c] = k;
      }
    });
    heap_.clear();
    for (size_t c = 0; c < n; ++c)
      for (uint8_t k = 0; k < count[c]; ++k) heap_.push_back(cand[c * kMaxCandidates + k]);
    std::make_heap(heap_.begin(), heap_.end(), worse);
    int64_t accepted = 0;
    Change ch;
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), worse);
      const Move m = heap_.back();
      heap_.pop_back();
      if (!build(m, &ch)) continue;  // no longer applicable
      const size_t kind = m.kind;
      ++r->tried[kind];
      const double e = energyAfter(ch);
      if (!(e < energy_ - kRelTol * std::abs(energy_))) continue;
      if (ch.open_slot >= 0 && !st_.tryOpen({ch.open_slot})) {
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
      }
      commit(ch);
      energy_ = e;
      ++r->accepted[kind];
      ++accepted;
      pushFollowUps(ch);
    }
    return accepted;
  }

  // Everything a compound round changes, for restoring it when it does not pay.
  struct Snapshot {
    std::vector<FaceOffsets> off;
    std::vector<Moments> box;
    SupportState st;
    double energy;
  };
  Snapshot snapshot() const { return Snapshot{s_.off, box_, st_, energy_}; }
  void restore(const Snapshot& sn) {
    s_.off = sn.off;
    box_ = sn.box;
    st_ = sn.st;
    recomputeTotal();
    std::fill(refused_.begin(), refused_.end(), 0);
  }
  double currentEnergy() {
    recomputeTotal();
    return energy_;
  }

  // The compound move "open all, repair" (refine.h). Returns false when some lower edge had no
  // closable holder (the state is then partly changed: the caller restores its snapshot).
  bool openAllAndRepair(RefineResult* r) {
    recomputeTotal();
    std::fill(refused_.begin(), refused_.end(), 0);
    const size_t n = g_.size();
    // 1. Every opening that alone would lower the energy, support ignored, all at once.
    std::vector<int32_t> open;
    Change ch;
    for (size_t c = 0; c < n; ++c) {
      for (int a = 0; a < 3; ++a) {
        if (!build(Move{0.0, int32_t(c), uint8_t(RefineMove::kOpenFace), uint8_t(a)}, &ch)) continue;
        if (energyAfter(ch) < energy_) open.push_back(ch.open_slot);
      }
    }
    for (const int32_t sl : open) {
      if (!build(Move{0.0, sl / 3, uint8_t(RefineMove::kOpenFace), uint8_t(sl % 3)}, &ch)) continue;
      commit(ch);
    }
    st_.setPresent(open, false);
    r->compound_opened += int64_t(open.size());
    // 2. Repair bottom-up: min-heap of (level, slot) of faces that may be unsupported. When a
    // face is popped every face below it is present and supported or absent, except holders
    // closed by this repair that are still pending (they are lower, so they come first).
    std::vector<std::pair<int32_t, int32_t>> heap;
    for (const Face& f : st_.unsupportedFaces()) heap.emplace_back(f.v.sum(), st_.trackedSlot(f));
    std::make_heap(heap.begin(), heap.end(), std::greater<>());
    while (!heap.empty()) {
      std::pop_heap(heap.begin(), heap.end(), std::greater<>());
      const int32_t sl = heap.back().second;
      heap.pop_back();
      if (!st_.present(sl) || st_.supported(sl)) continue;
      for (int t = 0; t < 2; ++t) {
        const auto h = holdersOf(sl, t);
        if (ok(h[0]) || ok(h[1])) continue;
        if ((h[0] >= 0 && st_.present(h[0])) || (h[1] >= 0 && st_.present(h[1]))) continue;
        const int best = chooseHolder(h);
        if (best < 0) return false;
        const int32_t hs = h[size_t(best)];
        closeFace(hs);
        ++r->compound_closed;
        heap.emplace_back(st_.face(hs).v.sum(), hs);
        std::push_heap(heap.begin(), heap.end(), std::greater<>());
      }
    }
    recomputeTotal();
    return st_.allSupported();
  }

 private:
  static constexpr double kInfCost = 1e30;
  static constexpr int kRepairMaxDepth = 16;  // levels searched below a holder

  // Which of two absent holders (tracked slots) of an edge to close: the one with the lower
  // closeCost() at the smallest search depth 2, 4, 8, 16 at which either is finite; on equal
  // costs (or both infinite) the first, F_a(v - e_c), which continues the face's own plane.
  // (Breaking ties by the energy of the closing instead was measured worse on all three
  // samples: consistent planes let later repairs reuse the walls.) -1 when neither is closable.
  int chooseHolder(const std::array<int32_t, 2>& h) {
    const bool can0 = closable(h[0]), can1 = closable(h[1]);
    if (!can0 || !can1) return can0 ? 0 : can1 ? 1 : -1;
    double c[2] = {kInfCost, kInfCost};
    for (int d = 2; d <= kRepairMaxDepth; d *= 2) {
      for (int k = 0; k < 2; ++k) {
        newMemo();
        c[k] = closeCost(h[size_t(k)], d);
      }
      if (c[0] < kInfCost || c[1] < kInfCost) break;
    }
    return c[1] < c[0] ? 1 : 0;
  }
  // Tracked slots of the two holders of lower edge t (0: (v, e_b), 1: (v, e_c)) of the face of
  // tracked slot sl (support.h); -1 = a shell face (always holds). Tabulated on first use.
  std::array<int32_t, 2> holdersOf(int32_t sl, int t) {
    if (hold_.empty()) {
      const size_t ns = 6 * g_.size();
      hold_.assign(4 * ns, -1);
      const auto unit = [](int axis) {
        Ijk e = Ijk::Zero();
        e[axis] = 1;
        return e;
      };
      for (size_t x = 0; x < ns; ++x) {
        const Face f = st_.face(int32_t(x));
        if (!st_.interior(int32_t(x)) && st_.trackedSlot(f) != int32_t(x)) continue;  // unused
        for (int u = 0; u < 2; ++u) {
          const int a = f.axis, b = (a + 1 + u) % 3, cc = 3 - a - b;
          hold_[4 * x + size_t(2 * u)] = st_.trackedSlot(Face{a, Ijk(f.v - unit(cc))});
          hold_[4 * x + size_t(2 * u + 1)] = st_.trackedSlot(Face{cc, Ijk(f.v - unit(a))});
        }
      }
    }
    return {hold_[4 * size_t(sl) + size_t(2 * t)], hold_[4 * size_t(sl) + size_t(2 * t + 1)]};
  }
  bool ok(int32_t sl) const { return sl < 0 || (st_.present(sl) && st_.supported(sl)); }
  // An absent interior face that can get tau_min on both sides (widthOk() of both boxes).
  bool closable(int32_t sl) const {
    if (sl < 0 || !st_.interior(sl) || st_.present(sl)) return false;
    const int32_t c = sl / 3;
    const int a = sl % 3;
    const int32_t d = st_.neighbors(c)[size_t(2 * a)];
    const auto okWith = [&](const FaceOffsets& o, size_t side) {  // same arithmetic as widthOk
      bool hollow_box = true, wide = true;
      for (size_t x = 0; x < 3; ++x) {
        const double lo = 2 * x == side ? tau_min_ : o[2 * x];
        const double hi = 2 * x + 1 == side ? tau_min_ : o[2 * x + 1];
        hollow_box = hollow_box && lo + hi < 1.0;
        wide = wide && !(1.0 - lo - hi < w_req_);
      }
      return !hollow_box || wide;
    };
    return okWith(s_.off[size_t(c)], size_t(2 * a)) && okWith(s_.off[size_t(d)], size_t(2 * a + 1));
  }
  // Closings needed so that face sl is present and supported, searching `depth` levels down:
  // 0 when it already is; else 1 (if closable, else kInfCost) plus, per lower edge, the smaller
  // cost of its two holders (a tree bound: faces shared below are counted per path). kInfCost
  // when support is not reached within `depth` levels. Memoized per newMemo().
  double closeCost(int32_t sl, int depth) {
    if (sl >= 0 && memo_stamp_[size_t(sl)] == memo_epoch_) return memo_val_[size_t(sl)];
    if (ok(sl)) return 0;
    if (!closable(sl) || depth == 0) return kInfCost;
    memo_stamp_[size_t(sl)] = memo_epoch_;
    double cost = 1.0;
    for (int t = 0; t < 2 && cost < kInfCost; ++t) {
      const auto h = holdersOf(sl, t);
      cost = std::min(cost + std::min(closeCost(h[0], depth - 1), closeCost(h[1], depth - 1)), kInfCost);
    }
    memo_val_[size_t(sl)] = cost;
    return cost;
  }
  void newMemo() {
    if (memo_stamp_.empty()) {
      memo_stamp_.assign(6 * g_.size(), 0);
      memo_val_.assign(6 * g_.size(), 0.0);
    }
    if (++memo_epoch_ == 0) {
      std::fill(memo_stamp_.begin(), memo_stamp_.end(), 0);
      memo_epoch_ = 1;
    }
  }
  void closeFace(int32_t sl) {
    Change ch;
    if (!build(Move{0.0, sl / 3, uint8_t(RefineMove::kCloseFace), uint8_t(sl % 3)}, &ch))
      throwError(ErrorCode::kInternal, "refine: repair closes an unclosable face");
    commit(ch);
    st_.setPresent({sl}, true);
  }

  Moments boxOf(int32_t c, const FaceOffsets& o) const {
    return hollowBoxMoments(g_.geom, g_.cells[size_t(c)], o, ref_);
  }
  // Heap order: the move with the lowest scored energy first; ties by cell, kind, arg.
  static bool worse(const Move& a, const Move& b) {
    if (a.energy != b.energy) return a.energy > b.energy;
    if (a.cell != b.cell) return a.cell > b.cell;
    if (a.kind != b.kind) return a.kind > b.kind;
    return a.arg > b.arg;
  }
  void pushIfImproving(const Move& m) {
    if (!opt_.moves[m.kind]) return;
    Change ch;
    if (!build(m, &ch)) return;
    const double e = energyAfter(ch);
    if (!(e < energy_ - kRelTol * std::abs(energy_))) return;
    heap_.push_back(Move{e, m.cell, m.kind, m.arg});
    std::push_heap(heap_.begin(), heap_.end(), worse);
  }
  // Moves that an accepted change can make applicable within the same pass: opening the faces
  // of every changed cell (a hollowed cell can now be opened) and opening the holders of an
  // opened face (a wall that only held the opened face is free now).
  void pushFollowUps(const Change& ch) {
    const uint8_t open = uint8_t(RefineMove::kOpenFace);
    for (int i = 0; i < ch.n; ++i) {
      const int32_t c = ch.cell[size_t(i)];
      const auto& nb = st_.neighbors(c);
      for (int a = 0; a < 3; ++a) {
        pushIfImproving(Move{0.0, c, open, uint8_t(a)});
        if (nb[size_t(2 * a + 1)] >= 0) pushIfImproving(Move{0.0, nb[size_t(2 * a + 1)], open, uint8_t(a)});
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
          pushIfImproving(Move{0.0, sl / 3, open, uint8_t(sl % 3)});
        }
      }
    }
  }
  static bool hollow(const FaceOffsets& o) {
    return o[0] + o[1] < 1.0 && o[2] + o[3] < 1.0 && o[4] + o[5] < 1.0;
  }
  bool widthOk(const FaceOffsets& o) const {
    if (!hollow(o)) return true;
    for (int a = 0; a < 3; ++a)
      if (1.0 - o[2 * a] - o[2 * a + 1] < w_req_) return false;
    return true;
  }
  double energyOf(const Moments& m) const {
    if (!(m.v > 0.0)) return std::numeric_limits<double>::infinity();
    if (spec_.goal == Goal::kStand) {
      const Eigen::Vector2d d = m.p.head<2>() / m.v - spec_.target;
      return 0.5 * d.squaredNorm();
    }
    return energy(m, spec_);
  }
  void recomputeTotal() {
    Moments voids;
    for (const Moments& b : box_) voids += b;
    total_ = body_ref_ - voids;
    energy_ = energyOf(total_);
  }
  double energyAfter(const Change& ch) const {
    Moments m = total_;
    for (int i = 0; i < ch.n; ++i) {
      m += box_[size_t(ch.cell[size_t(i)])];
      m -= boxOf(ch.cell[size_t(i)], ch.off[size_t(i)]);
    }
    return energyOf(m);
  }
  void commit(const Change& ch) {
    for (int i = 0; i < ch.n; ++i) {
      const size_t c = size_t(ch.cell[size_t(i)]);
      const Moments nb = boxOf(int32_t(c), ch.off[size_t(i)]);
      total_ += box_[c];
      total_ -= nb;
      box_[c] = nb;
      s_.off[c] = ch.off[size_t(i)];
    }
  }
  void add(Change* ch, int32_t c, const FaceOffsets& o) const {
    ch->cell[size_t(ch->n)] = c;
    ch->off[size_t(ch->n)] = o;
    ++ch->n;
  }

  // Fills *ch for move m at the current state; false when the move does not apply.
  bool build(const Move& m, Change* ch) const {
    *ch = Change{};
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

  Structure& s_;
  const CellGrid& g_;
  SupportState st_;
  RefineOptions opt_;
  ObjectiveSpec spec_;  // target / spin point relative to ref_
  Eigen::Vector3d ref_ = Eigen::Vector3d::Zero();
  Moments body_ref_;
  double tau_min_ = 0.0, w_req_ = 0.0;
  std::vector<Moments> box_;  // per cell: void box about ref_
  std::vector<Move> heap_;    // candidate moves of the current pass (heap by `worse`)
  // Per interior slot: its opening was refused by the support rule and nothing that could
  // change that verdict has happened since (a face it holds opened, or any face closed).
  // Presence alone decides support, so skipping these is exact, not a heuristic.
  std::vector<uint8_t> refused_;
  Moments total_;             // carved object about ref_
  double energy_ = 0.0;
  std::vector<int32_t> hold_;  // per tracked slot: holdersOf() table (4 entries)
  // closeCost() memo, valid where memo_stamp_ == memo_epoch_.
  std::vector<uint32_t> memo_stamp_;
  std::vector<double> memo_val_;
  uint32_t memo_epoch_ = 0;
};

}  // namespace

RefineResult refine(const Moments& body, const ObjectiveSpec& spec, Structure* s,
                    const RefineOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throwError(ErrorCode::kBadOptions, why);
  if (!spec.IsValid(&why)) throwError(ErrorCode::kBadOptions, "refine: " + why);
  if (!s || !s->grid || s->off.size() != s->grid->size())
    throwError(ErrorCode::kBadInput, "refine: structure without grid or of another grid");
  RefineResult r;
  r.energy_before = energy(body, *s, spec);
  const Structure original = *s;
  {
    Refiner rf(body, spec, s, options);
    if (!rf.supportFree()) throwError(ErrorCode::kBadInput, "refine: input is not support-free");
    const auto greedy = [&] {
      for (int p = 0; p < options.max_passes; ++p) {
        ++r.passes;
        if (rf.pass(&r) == 0) break;
      }
    };
    greedy();
    const bool compound = options.moves[size_t(RefineMove::kOpenFace)] &&
                          options.moves[size_t(RefineMove::kCloseFace)];
    for (int round = 0; compound && round < options.compound_rounds; ++round) {
      auto snap = rf.snapshot();
      ++r.compound_tried;
      if (rf.openAllAndRepair(&r)) greedy();
      const double e = rf.currentEnergy();
      if (rf.supportFree() && e < snap.energy - kRelTol * std::abs(snap.energy)) {
        ++r.compound_accepted;
        continue;
      }
      rf.restore(snap);
      break;
    }
    r.face_evaluations = rf.evaluations();
  }
  for (int k = 0; k < kNumRefineMoves; ++k) {
    r.moves_tried += r.tried[size_t(k)];
    r.moves_accepted += r.accepted[size_t(k)];
  }
  r.energy_after = energy(body, *s, spec);
  if (r.energy_after > r.energy_before) {  // rounding only; keep the promise
    *s = original;
    r.energy_after = r.energy_before;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

RefineResult refine(const Moments& body, const ObjectiveSpec& spec, DitherResult* d,
                    const RefineOptions& options) {
  if (!d) throwError(ErrorCode::kBadInput, "refine: no dithering result");
  RefineResult r = refine(body, spec, &d->structure, options);
  relabelCavities(d);
  return r;
}

}  // namespace sfcarve
