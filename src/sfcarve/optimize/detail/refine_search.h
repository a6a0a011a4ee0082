// The refine search state (refine.h), internal to the refine module: split over refine.cc
// (single-move passes, move construction, exact energies) and refine_repair.cc (the compound
// move "open all, repair"). Not a public API: use refine() (refine.h).
#pragma once
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "sfcarve/core/detail/default_init.h"
#include "sfcarve/optimize/refine.h"
#include "sfcarve/lattice/support.h"

namespace sfcarve {
namespace refine_internal {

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
  Refiner(const Moments& body, const Objective& objective, Structure* s,
          const RefineOptions& o);

  bool supportFree() const { return st_.allSupported(); }
  int64_t evaluations() const { return st_.evaluations(); }

  // One pass; returns the number of accepted moves. full: score every cell; else only the
  // dirty cells (those whose candidate moves a move accepted since the last scan changed
  // locally: the changed cells and their face neighbours, two layers under a print model).
  // A local pass is only allowed when localPassOk().
  int64_t pass(RefineResult* r, bool full);
  // True when the dirty list covers every local change since the last scan: false after a
  // full-structure change (restore, a compound round) or an accepted closing (which may make
  // any refused opening possible again).
  bool localPassOk() const { return local_ok_; }

  // Everything a compound round changes, for restoring it when it does not pay: the offsets
  // and the support marks (box_ is a function of the offsets, recomputed by restore()).
  struct Snapshot {
    std::vector<FaceOffsets> off;
    SupportState::Marks st;
    double energy;
  };
  Snapshot snapshot() const { return Snapshot{s_.off, st_.marks(), energy_}; }
  void restore(const Snapshot& sn);
  double currentEnergy();

  // The compound move "open all, repair" (refine.h). Returns false when some lower edge had no
  // closable holder (the state is then partly changed: the caller restores its snapshot).
  bool openAllAndRepair(RefineResult* r);

 private:
  static constexpr double kInfCost = 1e30;
  static constexpr int kRepairMaxDepth = 16;  // levels searched below a holder

  // Which of two absent holders (tracked slots) of an edge to close: the one with the lower
  // closeCost() at the smallest search depth 2, 4, 8, 16 at which either is finite; on equal
  // costs (or both infinite) the first, F_a(v - e_c), which continues the face's own plane.
  // (Breaking ties by the energy of the closing instead was measured worse on all three
  // samples: consistent planes let later repairs reuse the walls.) -1 when neither is closable.
  int chooseHolder(const std::array<int32_t, 2>& h);
  // Tracked slots of the two holders of lower edge t (0: (v, e_b), 1: (v, e_c)) of the face of
  // tracked slot sl (support.h); -1 = a shell face (always holds).
  std::array<int32_t, 2> holdersOf(int32_t sl, int t) const {
    const auto& h = st_.holders(sl);
    return {h[size_t(2 * t)], h[size_t(2 * t + 1)]};
  }
  bool ok(int32_t sl) const { return sl < 0 || (st_.present(sl) && st_.supported(sl)); }
  // An absent interior face that can get tau_min on both sides (widthOk() of both boxes).
  bool closable(int32_t sl) const;
  // Closings needed so that face sl is present and supported, searching `depth` levels down:
  // 0 when it already is; else 1 (if closable, else kInfCost) plus, per lower edge, the smaller
  // cost of its two holders (a tree bound: faces shared below are counted per path). kInfCost
  // when support is not reached within `depth` levels. Memoized per newMemo().
  // Every holder is exactly one level (i+j+k) below the face it holds, so the depth left at a
  // face is its level minus (level(root) - depth) whatever the path: within one search the
  // memoized cost of a face is a function of the face alone, and the two holders of an edge
  // (both one level below the face) can share one memo exactly. Reads rstate_, not st_.
  struct MemoEntry {
    uint32_t stamp;
    float val;  // costs are integers < 2^17 (exact in a float); kInfCost stored as inf
  };
  struct Memo {
    std::vector<MemoEntry> e;  // per interior slot (the only memoized ones)
    uint32_t epoch = 0;
  };
  double closeCost(int32_t sl, int depth, Memo* memo) const;
  void newMemo(Memo* memo) const;
  // Repair state per tracked slot, kept by openAllAndRepair() and closeFace(): ok(), else
  // closable(), else neither.
  enum : uint8_t { kStateOk = 0, kStateClosable = 1, kStateNone = 2 };
  uint8_t repairState(int32_t sl) const {
    return ok(sl) ? kStateOk : closable(sl) ? kStateClosable : kStateNone;
  }
  void closeFace(int32_t sl);
  // Support height per tracked slot (height_): the smallest depth at which closeCost() is
  // finite, capped at kRepairMaxDepth + 1 (= "not within any search"). 0 for ok faces,
  // kRepairMaxDepth + 1 for faces neither ok nor closable, else 1 + max over the lower edges of
  // the min over its two holders (a shell holder: 0). A function of rstate_ alone (no search
  // floor): closeCost(sl, d) is kInfCost exactly when height_[sl] > d, so searches skip such
  // faces, and chooseHolder() searches only at the depth its loop would have ended at.
  // computeHeights(): every slot, in level order (SupportState::byLevel()). closeFace()
  // queues the slots whose rstate_ changed (queueHeight()); updateHeights(L) recomputes the
  // queued slots up to level L and the faces above them whose height changes, in level order,
  // so every height at level <= L is then what computeHeights() would give. Heights are read
  // only by chooseHolder() (at and below its holders' level), which calls it first.
  static constexpr uint8_t kNoHeight = kRepairMaxDepth + 1;
  uint8_t heightOf(int32_t sl) const;
  void computeHeights();
  void queueHeight(int32_t sl);
  void updateHeights(int32_t max_level);

  Moments boxOf(int32_t c, const FaceOffsets& o) const;
  // box_ from the offsets (in parallel; each entry is a function of the offsets alone).
  void computeBoxes();
  // Print model (RefineOptions::print not solid): removed moments of cell c with its face
  // neighbours (print_model.h), the offsets of the cells of `ch` (may be null) replaced by the
  // changed ones; box_ then holds these instead of the void boxes.
  Moments cellRemoved(int32_t c, const Change* ch) const;
  // The cells whose removed moments a change affects under the print model: its cells and
  // their face neighbours, sorted and unique. Returns their number.
  int affected(const Change& ch, std::array<int32_t, 49>* out) const;
  // Heap order: the move with the lowest scored energy first; ties by cell, kind, arg.
  static bool worse(const Move& a, const Move& b) {
    if (a.energy != b.energy) return a.energy > b.energy;
    if (a.cell != b.cell) return a.cell > b.cell;
    if (a.kind != b.kind) return a.kind > b.kind;
    return a.arg > b.arg;
  }
  void pushIfImproving(const Move& m);
  // Moves that an accepted change can make applicable within the same pass: opening the faces
  // of every changed cell (a hollowed cell can now be opened) and opening the holders of an
  // opened face (a wall that only held the opened face is free now).
  void pushFollowUps(const Change& ch);
  static bool hollow(const FaceOffsets& o) {
    return o[0] + o[1] < 1.0 && o[2] + o[3] < 1.0 && o[4] + o[5] < 1.0;
  }
  bool widthOk(const FaceOffsets& o) const;
  double energyOf(const Moments& m) const;
  // energyOf() from volume and first moment alone, for an objective that reads no second
  // moments (inf unless v > 0).
  double firstMomentEnergy(double v, const Eigen::Vector3d& p) const;
  void recomputeTotal();
  double energyAfter(const Change& ch) const;
  void commit(const Change& ch);
  void markDirty(int32_t c);
  void clearDirty();
  void add(Change* ch, int32_t c, const FaceOffsets& o) const;
  // Fills *ch for move m at the current state; false when the move does not apply.
  bool build(const Move& m, Change* ch) const;

  Structure& s_;
  const CellGrid& g_;
  SupportState st_;
  RefineOptions opt_;
  const Objective& objective_;
  Eigen::Vector3d ref_ = Eigen::Vector3d::Zero();
  Moments body_ref_;
  double tau_min_ = 0.0, w_req_ = 0.0;
  FirstTouchArray<Moments> box_;  // per cell: void box about ref_ (computeBoxes)
  std::vector<Move> sorted_;  // scored candidate moves of the current pass, best first
  std::vector<Move> heap_;    // follow-up moves of the current pass (heap by `worse`)
  // Per interior slot: its opening was refused by the support rule and nothing that could
  // change that verdict has happened since (a face it holds opened, or any face closed).
  // Presence alone decides support, so skipping these is exact, not a heuristic.
  std::vector<uint8_t> refused_;
  // Cells to rescore in the next local pass (unique; dirty_[c] != 0 iff c is listed).
  std::vector<uint8_t> dirty_;
  std::vector<int32_t> dirty_list_;
  bool local_ok_ = false;
  Moments total_;             // carved object about ref_
  double energy_ = 0.0;
  Memo memo_;                    // of chooseHolder()
  std::vector<uint8_t> rstate_;  // per tracked slot: repairState() during a repair
  std::vector<int32_t> changed_;  // scratch of closeFace()
  std::vector<uint8_t> height_;   // per tracked slot, see heightOf()
  std::vector<uint8_t> hqueued_;  // per tracked slot: queued (queueHeight())
  // Queued slots by level: hbucket_[level - hbase_]; none below level hlow_.
  std::vector<std::vector<int32_t>> hbucket_;
  int32_t hbase_ = 0, hlow_ = 0;
};

}  // namespace refine_internal
}  // namespace sfcarve
