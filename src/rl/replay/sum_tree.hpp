// Sum tree over n leaf priorities: O(log n) update and prefix-sum sampling,
// O(n) rebuild. Leaves live at [n_pow2, 2 n_pow2) of a flat array.
#pragma once

#include <cstddef>
#include <vector>

namespace coadm::rl {

class SumTree {
 public:
  explicit SumTree(size_t capacity = 0);
  size_t capacity() const { return capacity_; }
  double total() const { return tree_.empty() ? 0.0 : tree_[1]; }
  double get(size_t i) const { return tree_[base_ + i]; }
  // Sets leaf i to p >= 0 and fixes the sums above it.
  void set(size_t i, double p);
  // Sets leaf i without fixing sums; call rebuild() after a batch of these.
  void set_lazy(size_t i, double p) { tree_[base_ + i] = p; }
  void rebuild();
  // The leaf whose cumulative range holds u, u in [0, total()).
  size_t find(double u) const;

 private:
  size_t capacity_ = 0, base_ = 1;
  std::vector<double> tree_;
};

}  // namespace coadm::rl
