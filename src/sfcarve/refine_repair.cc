// The compound move "open all, repair" of refine (refine.h): Refiner members that open
// every improving face at once and restore support bottom-up.
#include <algorithm>
#include <functional>
#include <utility>
#include <vector>

#include "sfcarve/error.h"
#include "sfcarve/refine_search.h"

namespace sfcarve {
namespace refine_internal {

bool Refiner::openAllAndRepair(RefineResult* r) {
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

int Refiner::chooseHolder(const std::array<int32_t, 2>& h) {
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

std::array<int32_t, 2> Refiner::holdersOf(int32_t sl, int t) {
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

double Refiner::closeCost(int32_t sl, int depth) {
  if (sl >= 0 && memo_stamp_[size_t(sl)] == memo_epoch_) return memo_val_[size_t(sl)];
  if (ok(sl)) return 0;
  if (!closable(sl) || depth == 0) return kInfCost;
  memo_stamp_[size_t(sl)] = memo_epoch_;
  double cost = 1.0;
  for (int t = 0; t < 2 && cost < kInfCost; ++t) {
    const auto h = holdersOf(sl, t);
    const double below = std::min(closeCost(h[0], depth - 1), closeCost(h[1], depth - 1));
    cost = std::min(cost + below, kInfCost);
  }
  memo_val_[size_t(sl)] = cost;
  return cost;
}

void Refiner::newMemo() {
  if (memo_stamp_.empty()) {
    memo_stamp_.assign(6 * g_.size(), 0);
    memo_val_.assign(6 * g_.size(), 0.0);
  }
  if (++memo_epoch_ == 0) {
    std::fill(memo_stamp_.begin(), memo_stamp_.end(), 0);
    memo_epoch_ = 1;
  }
}

void Refiner::closeFace(int32_t sl) {
  Change ch;
  if (!build(Move{0.0, sl / 3, uint8_t(RefineMove::kCloseFace), uint8_t(sl % 3)}, &ch))
    throwError(ErrorCode::kInternal, "refine: repair closes an unclosable face");
  commit(ch);
  st_.setPresent({sl}, true);
}

}  // namespace refine_internal
}  // namespace sfcarve
