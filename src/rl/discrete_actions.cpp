#include "rl/discrete_actions.hpp"

#include <cmath>

#include "core/error.hpp"

namespace coadm::rl {

namespace {

std::array<std::array<float, sim::kActionDim>, kDiscreteActions> make_table() {
  const float c45 = static_cast<float>(std::sqrt(0.5)), c30 = static_cast<float>(std::sqrt(0.75));
  const float dirs[7][3] = {{1, 0, 0},  {c45, c45, 0}, {c45, -c45, 0}, {0, 1, 0},
                            {0, -1, 0}, {c30, 0, 0.5f}, {c30, 0, -0.5f}};
  const float speeds[2] = {0.5f, 1.0f};
  const float yaws[3] = {-0.5f, 0.0f, 0.5f};
  std::array<std::array<float, sim::kActionDim>, kDiscreteActions> t{};
  for (int m = 0; m < 15; ++m) {
    float v[3] = {0, 0, 0};
    if (m > 0) {
      const int d = (m - 1) / 2, s = (m - 1) % 2;
      for (int k = 0; k < 3; ++k) v[k] = speeds[s] * dirs[d][k];
    }
    for (int y = 0; y < 3; ++y) t[static_cast<size_t>(3 * m + y)] = {v[0], v[1], v[2], yaws[y]};
  }
  return t;
}

}  // namespace

std::span<const std::array<float, sim::kActionDim>> discrete_actions() {
  static const auto table = make_table();
  return table;
}

int nearest_discrete_action(std::span<const float> a) {
  COADM_CHECK(a.size() == sim::kActionDim, "nearest_discrete_action: action size");
  const auto table = discrete_actions();
  int best = 0;
  float best_d = INFINITY;
  for (int k = 0; k < kDiscreteActions; ++k) {
    float d = 0;
    for (int j = 0; j < sim::kActionDim; ++j) {
      const float e = a[static_cast<size_t>(j)] - table[static_cast<size_t>(k)][static_cast<size_t>(j)];
      d += e * e;
    }
    if (d < best_d) best_d = d, best = k;
  }
  return best;
}

}  // namespace coadm::rl
