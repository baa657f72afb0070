#include "rl/replay/sum_tree.hpp"

#include "core/error.hpp"

namespace coadm::rl {

SumTree::SumTree(size_t capacity) : capacity_(capacity) {
  while (base_ < capacity_) base_ <<= 1;
  tree_.assign(2 * base_, 0.0);
}

void SumTree::set(size_t i, double p) {
  COADM_CHECK(i < capacity_ && p >= 0.0, "sum tree leaf out of range or negative priority");
  size_t k = base_ + i;
  tree_[k] = p;
  for (k >>= 1; k >= 1; k >>= 1) tree_[k] = tree_[2 * k] + tree_[2 * k + 1];
}

void SumTree::rebuild() {
  for (size_t k = base_ - 1; k >= 1; --k) tree_[k] = tree_[2 * k] + tree_[2 * k + 1];
}

size_t SumTree::find(double u) const {
  size_t k = 1;
  while (k < base_) {
    const double left = tree_[2 * k];
    if (u < left) {
      k = 2 * k;
    } else {
      u -= left;
      k = 2 * k + 1;
    }
  }
  size_t i = k - base_;
  // Rounding can land on an empty leaf past the end: step back to a filled one.
  while (i > 0 && (i >= capacity_ || tree_[base_ + i] <= 0.0)) --i;
  return i;
}

}  // namespace coadm::rl
