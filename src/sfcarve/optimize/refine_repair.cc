// The compound move "open all, repair" of refine (refine.h): Refiner members that open
// every improving face at once and restore support bottom-up.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "sfcarve/core/error.h"
#include "sfcarve/optimize/detail/refine_search.h"

namespace sfcarve {
namespace refine_internal {

bool Refiner::openAllAndRepair(RefineResult* r) {
  recomputeTotal();
  std::fill(refused_.begin(), refused_.end(), 0);
  const size_t n = g_.size();
  // 1. Every opening that alone would lower the energy, support ignored, all at once.
  // Scored in parallel (each against the same state), collected in slot order.
  std::vector<uint8_t> want(3 * n, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 256),
                    [&](const tbb::blocked_range<size_t>& rg) {
    Change c_ch;
    for (size_t c = rg.begin(); c != rg.end(); ++c)
      for (int a = 0; a < 3; ++a) {
        const Move m{0.0, int32_t(c), uint8_t(RefineMove::kOpenFace), uint8_t(a)};
        if (build(m, &c_ch) && energyAfter(c_ch) < energy_) want[3 * c + size_t(a)] = 1;
      }
  });
  std::vector<int32_t> open;
  for (size_t sl = 0; sl < 3 * n; ++sl)
    if (want[sl]) open.push_back(int32_t(sl));
  Change ch;
  for (const int32_t sl : open) {
    if (!build(Move{0.0, sl / 3, uint8_t(RefineMove::kOpenFace), uint8_t(sl % 3)}, &ch)) continue;
    commit(ch);
  }
  st_.setPresent(open, false);
  r->compound_opened += int64_t(open.size());
  rstate_.resize(6 * n);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, 6 * n, 4096),
                    [&](const tbb::blocked_range<size_t>& rg) {
    for (size_t sl = rg.begin(); sl != rg.end(); ++sl) rstate_[sl] = repairState(int32_t(sl));
  });
  computeHeights();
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

int Refiner::chooseHolder(const std::array<int32_t, 2>& h) {
  // The searches below read heights at the holders' level and below only.
  const int32_t hl = h[0] >= 0 ? h[0] : h[1];
  if (hl >= 0) updateHeights(st_.level(hl));
  const bool can0 = closable(h[0]), can1 = closable(h[1]);
  if (!can0 || !can1) return can0 ? 0 : can1 ? 1 : -1;
  // The depths 2, 4, 8, 16 are tried in turn until either cost is finite, i.e. until the depth
  // reaches the smaller support height: only that last search is run. Both infinite: 0.
  const int hmin = std::min(height_[size_t(h[0])], height_[size_t(h[1])]);
  if (hmin > kRepairMaxDepth) return 0;
  int d = 2;
  while (d < hmin) d *= 2;
  newMemo(&memo_);  // one memo for both holders: the same levels, so the same costs
  const double c0 = closeCost(h[0], d, &memo_);
  const double c1 = closeCost(h[1], d, &memo_);
  return c1 < c0 ? 1 : 0;
}

bool Refiner::closable(int32_t sl) const {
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

double Refiner::closeCost(int32_t sl, int depth, Memo* memo) const {
  if (sl < 0) return 0;  // a shell face holds
  if (height_[size_t(sl)] > depth) return kInfCost;  // exact (heightOf()); ok faces: height 0
  if (rstate_[size_t(sl)] == kStateOk) return 0;
  // Here the face is closable with height <= depth, so depth >= 1.
  MemoEntry& e = memo->e[size_t(sl)];  // closable: an interior slot
  if (e.stamp == memo->epoch) return e.val < float(kInfCost) ? double(e.val) : kInfCost;
  e.stamp = memo->epoch;
  double cost = 1.0;
  for (int t = 0; t < 2 && cost < kInfCost; ++t) {
    const auto h = holdersOf(sl, t);
    const double below =
        std::min(closeCost(h[0], depth - 1, memo), closeCost(h[1], depth - 1, memo));
    cost = std::min(cost + below, kInfCost);
  }
  memo->e[size_t(sl)].val = cost < kInfCost ? float(cost) : std::numeric_limits<float>::infinity();
  return cost;
}

void Refiner::newMemo(Memo* memo) const {
  if (memo->e.empty()) memo->e.assign(3 * g_.size(), MemoEntry{0, 0.0f});
  if (++memo->epoch == 0) {
    std::fill(memo->e.begin(), memo->e.end(), MemoEntry{0, 0.0f});
    memo->epoch = 1;
  }
}

void Refiner::closeFace(int32_t sl) {
  Change ch;
  if (!build(Move{0.0, sl / 3, uint8_t(RefineMove::kCloseFace), uint8_t(sl % 3)}, &ch))
    throwError(ErrorCode::kInternal, "refine: repair closes an unclosable face");
  commit(ch);
  st_.setPresent({sl}, true);
  // rstate_ of the faces whose closable() or ok() may have changed: the faces of the two cells
  // (their offsets changed) and the faces whose presence or support changed.
  changed_.clear();
  for (int i = 0; i < ch.n; ++i) {
    const int32_t c = ch.cell[size_t(i)];
    const auto& nb = st_.neighbors(c);
    for (int a = 0; a < 3; ++a) {
      changed_.push_back(3 * c + a);
      if (nb[size_t(2 * a + 1)] >= 0) changed_.push_back(3 * nb[size_t(2 * a + 1)] + a);
    }
  }
  st_.lastChanged(&changed_);
  for (const int32_t x : changed_) {
    rstate_[size_t(x)] = repairState(x);
    queueHeight(x);
  }
}

uint8_t Refiner::heightOf(int32_t sl) const {
  const uint8_t state = rstate_[size_t(sl)];
  if (state == kStateOk) return 0;
  if (state != kStateClosable) return kNoHeight;
  int worst = 0;
  for (int t = 0; t < 2; ++t) {
    const auto h = holdersOf(sl, t);
    const int a = h[0] < 0 ? 0 : height_[size_t(h[0])];
    const int b = h[1] < 0 ? 0 : height_[size_t(h[1])];
    worst = std::max(worst, std::min(a, b));
  }
  return uint8_t(std::min(worst + 1, int(kNoHeight)));
}

void Refiner::computeHeights() {
  height_.assign(rstate_.size(), kNoHeight);  // unused slots are never read
  hqueued_.assign(rstate_.size(), 0);
  hbucket_.clear();
  hlow_ = std::numeric_limits<int32_t>::max();
  for (const int32_t sl : st_.byLevel()) height_[size_t(sl)] = heightOf(sl);  // holders first
}

void Refiner::queueHeight(int32_t x) {
  if (x < 0 || hqueued_[size_t(x)]) return;
  hqueued_[size_t(x)] = 1;
  const int32_t level = st_.level(x);
  if (hbucket_.empty()) hbase_ = level;
  if (level < hbase_) {  // buckets for the levels below the lowest one so far
    hbucket_.insert(hbucket_.begin(), size_t(hbase_ - level), std::vector<int32_t>());
    hbase_ = level;
  }
  const size_t b = size_t(level - hbase_);
  if (b >= hbucket_.size()) hbucket_.resize(b + 1);
  hbucket_[b].push_back(x);
  hlow_ = std::min(hlow_, level);
}

void Refiner::updateHeights(int32_t max_level) {
  // Level order: every face is recomputed after all queued faces below it, so a face's height
  // is final once nothing at or below its level is queued. Faces above max_level wait (the
  // closings of several repairs below them are then taken into account in one recomputation).
  // A face's height reads its holders only, all one level below it: within a level the order
  // does not matter, and recomputing a face queues only faces one level above.
  for (; hlow_ <= max_level; ++hlow_) {
    const int64_t b = int64_t(hlow_) - hbase_;
    if (b >= int64_t(hbucket_.size())) {
      hlow_ = std::numeric_limits<int32_t>::max();  // nothing is queued
      return;
    }
    for (size_t i = 0; i < hbucket_[size_t(b)].size(); ++i) {
      const int32_t x = hbucket_[size_t(b)][i];  // by index: queueing may grow hbucket_
      hqueued_[size_t(x)] = 0;
      const uint8_t h = heightOf(x);
      if (h == height_[size_t(x)]) continue;
      height_[size_t(x)] = h;
      for (const int32_t y : st_.dependents(x)) queueHeight(y);
    }
    hbucket_[size_t(b)].clear();
  }
}

}  // namespace refine_internal
}  // namespace sfcarve
