#include "sim/vec_env.hpp"

#include <algorithm>

#include "core/error.hpp"

namespace coadm::sim {

VecEnv::VecEnv(const WorldConfig& config, int num_envs, uint64_t seed, int num_threads)
    : pool_(std::max(1, std::min(num_threads, num_envs))) {
  if (num_envs < 1) throw UserError("VecEnv: num_envs must be at least 1");
  worlds_.reserve(static_cast<size_t>(num_envs));
  for (int m = 0; m < num_envs; ++m) {
    worlds_.push_back(std::make_unique<World>(config, seed + static_cast<uint64_t>(m)));
  }
  n_ = worlds_[0]->n_uav();
  obs_dim_ = worlds_[0]->layout().size;
  state_dim_ = worlds_[0]->layout().global_size;
  const auto M = static_cast<size_t>(num_envs), n = static_cast<size_t>(n_);
  obs_.resize(M * n * static_cast<size_t>(obs_dim_));
  state_.resize(M * static_cast<size_t>(state_dim_));
  final_obs_.resize(obs_.size());
  final_state_.resize(state_.size());
  reward_.resize(M * n);
  team_reward_.resize(M);
  returns_.resize(M * n);
  done_.resize(M * n);
  danger_.resize(M * n);
  safe_distance_ = config.reward.safe_distance_m;
  ended_.resize(M);
  per_env_.resize(M);
  finished_.reserve(M);
  for (size_t m = 0; m < M; ++m) {
    worlds_[m]->bind(std::span<float>(obs_).subspan(m * n * static_cast<size_t>(obs_dim_),
                                                    n * static_cast<size_t>(obs_dim_)),
                     std::span<float>(state_).subspan(m * static_cast<size_t>(state_dim_),
                                                      static_cast<size_t>(state_dim_)));
  }
}

void VecEnv::reset() {
  pool_.parallel_for(worlds_.size(), [&](size_t m) { worlds_[m]->reset(); });
  std::fill(done_.begin(), done_.end(), 0);
  std::fill(danger_.begin(), danger_.end(), 0);
  std::fill(ended_.begin(), ended_.end(), 0);
  std::fill(returns_.begin(), returns_.end(), 0.0f);
  finished_.clear();
}

void VecEnv::set_obstacle_count(int obstacles) {
  for (auto& w : worlds_) w->set_obstacle_count(obstacles);
}

void VecEnv::step(std::span<const float> actions) {
  const auto n = static_cast<size_t>(n_);
  COADM_CHECK(actions.size() == worlds_.size() * n * kActionDim, "actions must be M x n x 4");
  pool_.parallel_for(worlds_.size(), [&](size_t m) {
    World& w = *worlds_[m];
    w.step(actions.subspan(m * n * kActionDim, n * kActionDim));
    const WorldState& s = w.state();
    for (size_t i = 0; i < n; ++i) {
      reward_[m * n + i] = s.reward[i];
      returns_[m * n + i] += s.reward[i];
      done_[m * n + i] = s.status[i] != UavStatus::kFlying;
      danger_[m * n + i] = (s.just_finished[i] && s.status[i] == UavStatus::kCrashed) ||
                           s.clearance_m[i] < safe_distance_;
    }
    team_reward_[m] = s.team_reward;
    ended_[m] = w.episode_over();
    if (!ended_[m]) return;
    // Keep the terminal observation, summarize, then start the next episode.
    const size_t od = n * static_cast<size_t>(obs_dim_), sd = static_cast<size_t>(state_dim_);
    std::copy_n(obs_.begin() + static_cast<std::ptrdiff_t>(m * od), od,
                final_obs_.begin() + static_cast<std::ptrdiff_t>(m * od));
    std::copy_n(state_.begin() + static_cast<std::ptrdiff_t>(m * sd), sd,
                final_state_.begin() + static_cast<std::ptrdiff_t>(m * sd));
    EpisodeSummary& e = per_env_[m];
    e = EpisodeSummary{};
    e.env = static_cast<int>(m);
    e.scenario_seed = w.scenario_seed();
    e.end = s.end;
    e.time_s = s.time_s;
    double ret = 0;
    for (size_t i = 0; i < n; ++i) {
      ret += returns_[m * n + i];
      returns_[m * n + i] = 0;
      e.uavs_done += s.status[i] == UavStatus::kDone;
      if (s.status[i] == UavStatus::kCrashed) {
        ++e.uavs_crashed;
        ++e.crashes[static_cast<size_t>(s.cause[i])];
      }
    }
    e.return_mean = ret / static_cast<double>(n);
    e.numerical_failures = s.numerical_failures;
    w.reset();
  });
  total_steps_ += static_cast<int64_t>(worlds_.size());
  finished_.clear();
  for (size_t m = 0; m < worlds_.size(); ++m) {
    if (!ended_[m]) continue;
    finished_.push_back(per_env_[m]);
    numerical_failures_ += per_env_[m].numerical_failures;
  }
}

}  // namespace coadm::sim
