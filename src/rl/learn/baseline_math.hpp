// The defining pieces of the baselines' updates (rl/learn/baselines.hpp),
// exposed so the tests can check each one (torch header).
#pragma once

#include <torch/torch.h>

#include <span>
#include <vector>

namespace coadm::rl::baseline {

// Double Q: the target network's value of the online network's greedy
// action. q_online, q_target (..., K) -> (...).
torch::Tensor double_q_value(const torch::Tensor& q_online, const torch::Tensor& q_target);

// TD3 target policy smoothing: clamp(tanh(mean) + clamp(N(0, std^2), -clip, clip), -1, 1).
torch::Tensor smoothed_target_action(const torch::Tensor& mean, double std, double clip);

// A centralized critic's input: the global state and every UAV's action,
// state (B, sd), actions (B, n, A) -> (B, sd + n A).
torch::Tensor critic_input(const torch::Tensor& state, const torch::Tensor& actions);

// The actions agent i's critic sees in its actor loss: the stored actions
// with agent i's own replaced by its policy's. buffer, policy (B, n, A) ->
// (n, B, n, A), [i, b, j] = policy[b, j] if i == j else buffer[b, j].
torch::Tensor own_action_substituted(const torch::Tensor& buffer, const torch::Tensor& policy);

// Per-item TD priority: mean |delta| over the item's weighted cells (dims:
// the dimensions summed per item), written to td.
void write_td(const torch::Tensor& abs_delta, const torch::Tensor& weight, std::span<float> td,
              std::vector<int64_t> dims);

}  // namespace coadm::rl::baseline
