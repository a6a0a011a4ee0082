// Fixed-size blocks of an index range, run in parallel with TBB. A caller that keeps one result
// per block and adds them in block order gets the same bits at any thread count (the low-rank
// solver, solve.cc, and UniformTauObjective's sums, objectives.cc).
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstddef>

namespace sfcarve {

// Number of blocks of `block` indices (0 = one block of all) that cover [0, n).
inline size_t numBlocks(size_t n, size_t block) {
  const size_t bs = block > 0 ? block : std::max<size_t>(n, 1);
  return (n + bs - 1) / bs;
}

// Calls f(begin, end, b) for every block b of `block` indices (0 = one block of all) out of
// [0, n), the last one possibly shorter: in the calling thread when there is one block,
// TBB-parallel (one block per task) when there are more.
template <typename F>
void forEachBlock(size_t n, size_t block, const F& f) {
  const size_t bs = block > 0 ? block : std::max<size_t>(n, 1);
  const size_t num = numBlocks(n, block);
  auto run = [&](size_t b) { f(b * bs, std::min(n, (b + 1) * bs), b); };
  if (num <= 1) {
    if (num == 1) run(0);
    return;
  }
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, num, 1),
      [&](const tbb::blocked_range<size_t>& r) {
        for (size_t b = r.begin(); b < r.end(); ++b) run(b);
      },
      tbb::simple_partitioner());
}

}  // namespace sfcarve
