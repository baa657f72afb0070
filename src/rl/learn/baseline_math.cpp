#include "rl/learn/baseline_math.hpp"

#include <algorithm>

namespace coadm::rl {

namespace baseline {

torch::Tensor double_q_value(const torch::Tensor& q_online, const torch::Tensor& q_target) {
  const torch::Tensor greedy = q_online.detach().argmax(-1, true);
  return q_target.gather(-1, greedy).squeeze(-1);
}

torch::Tensor smoothed_target_action(const torch::Tensor& mean, double std, double clip) {
  const torch::Tensor noise = (torch::randn_like(mean) * std).clamp(-clip, clip);
  return (torch::tanh(mean) + noise).clamp(-1.0, 1.0);
}

torch::Tensor critic_input(const torch::Tensor& state, const torch::Tensor& actions) {
  return torch::cat({state, actions.reshape({actions.size(0), -1})}, 1);
}

torch::Tensor own_action_substituted(const torch::Tensor& buffer, const torch::Tensor& policy) {
  const int64_t n = buffer.size(1);
  const torch::Tensor eye = torch::eye(n, buffer.options()).view({n, 1, n, 1});
  return eye * policy.unsqueeze(0) + (1 - eye) * buffer.unsqueeze(0);
}

// Per-item TD priority: mean |delta| over the item's weighted cells.
void write_td(const torch::Tensor& abs_delta, const torch::Tensor& weight, std::span<float> td,
              std::vector<int64_t> dims) {
  torch::NoGradGuard g;
  const torch::Tensor per = ((abs_delta * weight).sum(dims) / weight.sum(dims).clamp_min(1.0)).to(torch::kCPU).contiguous();
  std::copy_n(per.data_ptr<float>(), td.size(), td.data());
}

}  // namespace baseline

}  // namespace coadm::rl
