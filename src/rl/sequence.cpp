#include "rl/sequence.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace coadm::rl {

SequenceBuilder::SequenceBuilder(const SequenceLayout& layout) : layout_(layout) {
  COADM_CHECK(layout.n > 0 && layout.obs_dim > 0 && layout.length > 0 && layout.burn_in >= 0,
              "SequenceBuilder: bad layout");
  COADM_CHECK(layout.ray_offset + layout.rays <= layout.obs_dim, "SequenceBuilder: rays outside obs");
  begin_episode();
}

SequenceBuilder::Frame& SequenceBuilder::push_frame() {
  if (spare_.empty()) {
    window_.push_back(Frame{std::vector<float>(layout_.frame_size(), 0.0f),
                            std::vector<float>(layout_.h0_size(), 0.0f), false});
  } else {
    window_.push_back(std::move(spare_.back()));
    spare_.pop_back();
    Frame& f = window_.back();
    std::fill(f.data.begin(), f.data.end(), 0.0f);
    std::fill(f.hidden.begin(), f.hidden.end(), 0.0f);
    f.danger = false;
  }
  return window_.back();
}

void SequenceBuilder::begin_episode() {
  while (!window_.empty()) {
    spare_.push_back(std::move(window_.back()));
    window_.pop_back();
  }
  for (int i = 0; i < layout_.burn_in; ++i) push_frame();  // padding: all zeros
}

void SequenceBuilder::add_decision(std::span<const float> obs, std::span<const float> state,
                                   std::span<const float> alive, std::span<const float> hidden,
                                   std::span<const float> action, SequenceItems& out,
                                   std::span<const float> expert) {
  const SequenceLayout& L = layout_;
  COADM_CHECK(obs.size() == static_cast<size_t>(L.n * L.obs_dim) &&
                  state.size() == static_cast<size_t>(L.state_dim) &&
                  alive.size() == static_cast<size_t>(L.n) && hidden.size() == L.h0_size() &&
                  action.size() == static_cast<size_t>(L.n * L.action_dim) &&
                  expert.size() == (L.expert ? static_cast<size_t>(L.n * L.action_dim) : 0),
              "SequenceBuilder::add_decision: sizes");
  Frame& f = push_frame();
  std::copy(obs.begin(), obs.end(), f.data.begin() + static_cast<std::ptrdiff_t>(L.obs_off()));
  std::copy(state.begin(), state.end(), f.data.begin() + static_cast<std::ptrdiff_t>(L.state_off()));
  std::copy(action.begin(), action.end(), f.data.begin() + static_cast<std::ptrdiff_t>(L.action_off()));
  std::copy(alive.begin(), alive.end(), f.data.begin() + static_cast<std::ptrdiff_t>(L.alive_off()));
  std::copy(expert.begin(), expert.end(), f.data.begin() + static_cast<std::ptrdiff_t>(L.expert_off()));
  f.data[L.frame_ok_off()] = 1.0f;
  std::copy(hidden.begin(), hidden.end(), f.hidden.begin());
  if (static_cast<int>(window_.size()) == L.frames()) {
    emit(out);  // the newest frame is the bootstrap frame of this item
    // Keep burn_in + 1 frames: the next item's burn-in and its first loss frame.
    const auto drop = static_cast<std::ptrdiff_t>(L.length);
    for (auto it = window_.begin(); it != window_.begin() + drop; ++it) spare_.push_back(std::move(*it));
    window_.erase(window_.begin(), window_.begin() + drop);
  }
}

void SequenceBuilder::add_outcome(std::span<const float> reward, float team_reward,
                                  std::span<const uint8_t> danger, bool terminal, bool episode_end,
                                  std::span<const float> final_obs,
                                  std::span<const float> final_state,
                                  std::span<const float> final_alive, SequenceItems& out) {
  const SequenceLayout& L = layout_;
  COADM_CHECK(!window_.empty() && window_.back().data[L.frame_ok_off()] == 1.0f,
              "SequenceBuilder::add_outcome without a decision");
  COADM_CHECK(reward.size() == static_cast<size_t>(L.n) && danger.size() == static_cast<size_t>(L.n),
              "SequenceBuilder::add_outcome: sizes");
  Frame& f = window_.back();
  std::copy(reward.begin(), reward.end(), f.data.begin() + static_cast<std::ptrdiff_t>(L.reward_off()));
  f.data[L.step_ok_off()] = 1.0f;
  f.data[L.terminal_off()] = terminal ? 1.0f : 0.0f;
  f.data[L.team_off()] = team_reward;
  f.danger = std::any_of(danger.begin(), danger.end(), [](uint8_t d) { return d != 0; });
  if (!episode_end) return;
  // The final frame: where the episode ended (bootstrap target only).
  Frame& last = push_frame();
  std::copy(final_obs.begin(), final_obs.end(), last.data.begin() + static_cast<std::ptrdiff_t>(L.obs_off()));
  std::copy(final_state.begin(), final_state.end(),
            last.data.begin() + static_cast<std::ptrdiff_t>(L.state_off()));
  std::copy(final_alive.begin(), final_alive.end(),
            last.data.begin() + static_cast<std::ptrdiff_t>(L.alive_off()));
  last.data[L.frame_ok_off()] = 1.0f;
  if (static_cast<int>(window_.size()) > L.burn_in + 1) {
    while (static_cast<int>(window_.size()) < L.frames()) push_frame();  // back padding
    emit(out);
  }
  begin_episode();
}

void SequenceBuilder::emit(SequenceItems& out) {
  const SequenceLayout& L = layout_;
  COADM_CHECK(static_cast<int>(window_.size()) == L.frames(), "SequenceBuilder::emit: window size");
  const size_t base = out.payload.size();
  out.payload.resize(base + L.size());
  float* p = out.payload.data() + base;
  std::copy(window_[0].hidden.begin(), window_[0].hidden.end(), p);
  for (int fi = 0; fi < L.frames(); ++fi) {
    const Frame& f = window_[static_cast<size_t>(fi)];
    std::copy(f.data.begin(), f.data.end(), p + L.frame_begin(fi));
  }
  // The bootstrap frame's outcome belongs to the next item.
  float* boot = p + L.frame_begin(L.frames() - 1);
  boot[L.step_ok_off()] = 0.0f;
  boot[L.terminal_off()] = 0.0f;
  boot[L.team_off()] = 0.0f;
  std::fill(boot + L.reward_off(), boot + L.reward_off() + L.n, 0.0f);

  const size_t kbase = out.keys.size();
  out.keys.resize(kbase + L.key_dim(), 0.0f);
  float* key = out.keys.data() + kbase;
  bool danger = false;
  int loss = 0;
  for (int fi = L.burn_in; fi < L.burn_in + L.length; ++fi) {
    const Frame& f = window_[static_cast<size_t>(fi)];
    if (f.data[L.step_ok_off()] == 0.0f) continue;
    ++loss;
    danger = danger || f.danger;
    for (int i = 0; i < L.n; ++i) {
      const float* rays = f.data.data() + L.obs_off() + static_cast<size_t>(i * L.obs_dim + L.ray_offset);
      for (int r = 0; r < L.rays; ++r) key[i * L.rays + r] += 1.0f - rays[r];
    }
  }
  if (loss > 0) {
    for (size_t k = 0; k < L.key_dim(); ++k) key[k] /= static_cast<float>(loss);
  }
  out.danger.push_back(danger ? 1 : 0);
  out.loss_frames += loss;
  ++out.count;
}

}  // namespace coadm::rl
