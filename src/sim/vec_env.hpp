// M independent worlds stepped in parallel on a thread pool, writing into
// preallocated batch buffers, with auto-reset. World m is seeded seed + m,
// so the same seed gives the same batch of trajectories whatever the thread
// count.
//
// Buffers after step() (row-major, env m, UAV i):
//   obs      (M x n x obs_dim)   observation to act on next (after auto-reset:
//                                the first observation of the new episode)
//   state    (M x global_size)   global state, same convention
//   reward   (M x n)             reward of the decision just taken
//   done     (M x n)             1 once UAV i is not flying (done or crashed)
//   danger   (M x n)             1 when UAV i crashed during the decision or came
//                                closer than the safe distance c0 to an obstacle
//                                or UAV (a near miss; DESIGN.md section 4)
//   ended    (M)                 1 when env m's episode ended at this step; its
//                                final observation/state are in final_obs /
//                                final_state and its summary in finished()
// Every value in these buffers is finite: a numerical blow-up in a world ends
// its episode at once (World::numerical_failures), is counted in its summary
// and in numerical_failures(), and the world is reset like any ended one.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <vector>

#include "core/thread_pool.hpp"
#include "sim/world.hpp"

namespace coadm::sim {

struct EpisodeSummary {
  int env = 0;
  uint64_t scenario_seed = 0;
  EpisodeEnd end = EpisodeEnd::kRunning;
  double time_s = 0;
  double return_mean = 0;  // mean over UAVs of the summed reward
  int uavs_done = 0, uavs_crashed = 0;
  std::array<int, kNumCrashCauses> crashes{};
  int numerical_failures = 0;  // numerical blow-ups (the first ended the episode)
};

class VecEnv {
 public:
  VecEnv(const WorldConfig& config, int num_envs, uint64_t seed, int num_threads);

  int num_envs() const { return static_cast<int>(worlds_.size()); }
  int n_uav() const { return n_; }
  int obs_dim() const { return obs_dim_; }
  int state_dim() const { return state_dim_; }
  World& world(int m) { return *worlds_[static_cast<size_t>(m)]; }

  // Resets every world (scenario seeds drawn from each world's RNG).
  void reset();
  // actions: M x n x 4. Steps all worlds in parallel, auto-resets ended ones.
  void step(std::span<const float> actions);

  std::span<const float> obs() const { return obs_; }
  std::span<const float> state() const { return state_; }
  std::span<const float> reward() const { return reward_; }
  // (M) swarm-level reward of each world's last decision (WorldState::team_reward).
  std::span<const float> team_reward() const { return team_reward_; }
  // Obstacle count of every world's next generated scenarios (World::set_obstacle_count).
  void set_obstacle_count(int obstacles);
  std::span<const uint8_t> done() const { return done_; }
  std::span<const uint8_t> danger() const { return danger_; }
  std::span<const uint8_t> ended() const { return ended_; }
  std::span<const float> final_obs() const { return final_obs_; }
  std::span<const float> final_state() const { return final_state_; }
  // Episodes that ended during the last step(), in env order.
  const std::vector<EpisodeSummary>& finished() const { return finished_; }
  int64_t total_steps() const { return total_steps_; }
  // Numerical blow-ups over all worlds since construction.
  int64_t numerical_failures() const { return numerical_failures_; }

 private:
  int n_ = 0, obs_dim_ = 0, state_dim_ = 0;
  std::vector<std::unique_ptr<World>> worlds_;
  ThreadPool pool_;
  std::vector<float> obs_, state_, reward_, team_reward_, final_obs_, final_state_, returns_;
  std::vector<uint8_t> done_, danger_, ended_;
  std::vector<EpisodeSummary> per_env_, finished_;
  int64_t total_steps_ = 0;
  int64_t numerical_failures_ = 0;
  double safe_distance_ = 1.0;
};

}  // namespace coadm::sim
