// Disjoint sets over ids 0..n-1 (path halving). The smaller id of two united sets becomes the
// root, so a set's root is its lowest id and results do not depend on the order of unions.
#pragma once
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace sfcarve {

class UnionFind {
 public:
  explicit UnionFind(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int32_t find(int32_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void unite(int32_t a, int32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) {
      parent_[b] = a;
    } else {
      parent_[a] = b;
    }
  }

 private:
  std::vector<int32_t> parent_;
};

}  // namespace sfcarve
