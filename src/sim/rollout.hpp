// Flying a world with a policy: the loop every tool shares (coadm sim, the
// evaluation harness, tests). Decentralized: each UAV's action comes from
// its own observation and recurrent state.
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include "sim/policy.hpp"
#include "sim/world.hpp"

namespace coadm::sim {

struct RolloutStats {
  int64_t decisions = 0;        // world decisions taken
  int64_t uav_decisions = 0;    // policy calls
  double policy_seconds = 0.0;  // wall time inside Policy::act
};

// Runs the current episode of w to its end (or max_decisions), calling
// policy.act for every flying UAV at every decision. Recurrent state is
// reset at the start. on_decision(w) is called after each step if given.
template <typename OnDecision>
RolloutStats rollout(World& w, Policy& policy, int64_t max_decisions, OnDecision&& on_decision) {
  RolloutStats st;
  const int n = w.n_uav();
  const int rs = policy.recurrent_size();
  std::vector<float> recurrent(static_cast<size_t>(n * rs)), actions(static_cast<size_t>(n * kActionDim));
  for (int i = 0; i < n; ++i) {
    policy.reset(i, std::span<float>(recurrent.data() + i * rs, static_cast<size_t>(rs)));
  }
  while (!w.episode_over() && st.decisions < max_decisions) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
      std::span<float> a(actions.data() + i * kActionDim, kActionDim);
      if (w.state().status[static_cast<size_t>(i)] != UavStatus::kFlying) {
        std::fill(a.begin(), a.end(), 0.0f);
        continue;
      }
      policy.act(w.observation(i), std::span<float>(recurrent.data() + i * rs, static_cast<size_t>(rs)), a);
      ++st.uav_decisions;
    }
    st.policy_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    w.step(actions);
    ++st.decisions;
    on_decision(w);
  }
  return st;
}

inline RolloutStats rollout(World& w, Policy& policy, int64_t max_decisions = INT64_MAX) {
  return rollout(w, policy, max_decisions, [](const World&) {});
}

}  // namespace coadm::sim
