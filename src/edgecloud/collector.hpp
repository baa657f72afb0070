// The collecting side (an edge): M vectorized worlds, batched actor inference
// for all their UAVs (torch-free, rl/actor_model), sequence building, and the
// two transport interfaces. It flies the newest published actor, pulling a
// new one every `poll_every` steps; while none is newer it keeps flying the
// one it has.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "rl/actor_model.hpp"
#include "rl/predict/predicted_reward.hpp"
#include "rl/sequence.hpp"
#include "rl/train_config.hpp"
#include "edgecloud/transport.hpp"
#include "sim/vec_env.hpp"

namespace coadm::edgecloud {

// The learning types the roles carry.
using rl::ActorModel;
using rl::SequenceBuilder;
using rl::SequenceLayout;
using rl::TrainConfig;
using rl::SequenceItems;
namespace predict = rl::predict;

// Behaviour at VecEnv step k (counted from step0, so a resumed run continues
// its schedules), for every flying UAV:
//   k < demo_steps:    the expert's action (demonstrations)
//   expert world:      the expert's action (DAgger mixing: each episode that
//                      starts at step k is flown by the expert with probability
//                      expert_share * max(0, 1 - k / expert_share_decay_steps))
//   k < random_steps:  uniform in [-1, 1] (exploration warm-up)
//   otherwise:         tanh-Gaussian sample of the newest actor (sample: true)
//                      or its deterministic action tanh(mean) (sample: false)
//   an actor with a Q head (QMIX, MA2D3QN): epsilon-greedy over the discrete
//                      table, epsilon_k = epsilon_start + (epsilon_final -
//                      epsilon_start) min(1, k / epsilon_decay_steps); the
//                      uniform warm-up draws table rows (epsilon 1)
// plus N(0, sigma_k^2) exploration noise on each component, clipped to [-1, 1],
// sigma_k = noise * max(0, 1 - k / noise_decay_steps) (constant when
// noise_decay_steps is 0; none during the uniform warm-up).
// With an expert, every frame also records the expert's action on the same
// local observation (rl/sequence.hpp, the behaviour-cloning target).
//
// With the prediction network (predictor.on): every flying UAV keeps its
// window of graph frames (rl/predict/graph.hpp), one frame per decision from
// its own view; the published actor file carries the predictor, which runs
// for all UAVs of all worlds in one batch after every step. Its output
//   - completes the observation with the UAV's own node embedding
//     (embedding_dim > 0: the stored observation is world obs + embedding;
//     a time-out's final observation carries the UAV's last embedding);
//   - adjusts the reward of the decision just taken (reward mode predicted or
//     blend, rl/predict/predicted_reward.hpp; a UAV's last decision of a
//     flight keeps the world's reward: there is no frame after it);
//   - and every UAV's new frames go to the learner with each chunk
//     (GraphSegment pieces of its flight, dist/transport.hpp).
struct CollectorPredictor {
  bool on = false;
  int window = 8, horizon = 1;
  int embedding_dim = 0;  // L when the embedding feeds the actor, else 0
  double reward_blend = 1.0;  // beta of rl/predict/predicted_reward.hpp: 0 the world's reward,
                              // 1 the dense terms at the predicted state
                              // (predict::reward_blend_weight of the configured mode)
};
struct CollectorConfig {
  int num_envs = 8;
  int threads = 2;              // world stepping threads
  uint64_t seed = 1;
  int chunk_steps = 16;         // VecEnv steps per pushed chunk
  int poll_every = 16;          // VecEnv steps between policy polls
  int64_t step0 = 0;            // VecEnv steps already taken (resumed runs)
  int64_t random_steps = 0;     // VecEnv steps of uniform warm-up
  int64_t demo_steps = 0;       // VecEnv steps flown by the expert
  double expert_share = 0.0;    // probability that an episode is flown by the expert
  int64_t expert_share_decay_steps = 0;  // VecEnv steps of its linear decay (0: constant)
  double noise = 0.0;           // exploration noise std (Table 4 network_noise)
  bool sample = true;           // behaviour samples the actor's distribution
  int64_t noise_decay_steps = 0;  // VecEnv steps of its linear decay (0: constant)
  double epsilon_start = 1.0, epsilon_final = 0.05;  // Q-head actors (see above)
  int64_t epsilon_decay_steps = 0;  // VecEnv steps (0: epsilon_final throughout)
  // Builds one expert planner per world (empty: no expert).
  std::function<std::unique_ptr<sim::Policy>()> make_expert;
  int hidden = 128;
  int burn_in = 4, length = 8;
  CollectorPredictor predictor;
  // Curriculum over obstacle density: at VecEnv step k the worlds generate
  //   round(start + (N - start) min(1, k / curriculum_steps))
  // obstacles, N the world config's count (curriculum_start < 0: always N).
  int curriculum_start = -1;
  int64_t curriculum_steps = 0;  // VecEnv steps of the ramp
  // An edge of a distributed run: the schedules' step k is at least the
  // learner's count of world decisions (PolicySnapshot::env_steps, the whole
  // run's, all edges) / num_envs, so they advance with the run, not with this
  // edge alone.
  bool follow_learner_clock = false;
};

// The collection settings of a training configuration (the schedules in
// world decisions, one world; expert, predictor, sequence sizes). Every
// collector of a run starts from it: for_worlds gives M worlds' VecEnv steps,
// with `env_steps` world decisions already taken.
CollectorConfig collection_config(const TrainConfig& cfg);
CollectorConfig for_worlds(CollectorConfig c, int num_envs, int64_t env_steps);

// Epsilon of the epsilon-greedy behaviour at VecEnv step k (Q-head actors, see above).
double epsilon_at(const CollectorConfig& c, int64_t k);
// Obstacle count of the curriculum at VecEnv step k for a world of `target` obstacles.
int curriculum_obstacles_at(const CollectorConfig& c, int target, int64_t k);

class Collector {
 public:
  Collector(const sim::WorldConfig& world, const CollectorConfig& cfg, ExperienceSink& sink,
            PolicySource& source);
  ~Collector();

  // Collects until stop is set or the sink closes.
  void run(const std::atomic<bool>& stop);
  // One VecEnv step for all worlds (the first call waits for a policy).
  // Returns false when the transport is closed.
  bool step();
  uint64_t policy_version() const { return model_ ? model_->version : 0; }
  // The learner published its final snapshot: step() returns false from now on.
  bool finished() const { return finished_; }
  // The schedules' VecEnv step (see CollectorConfig::follow_learner_clock).
  int64_t schedule_step() const { return cfg_.step0 + env_steps_ + clock_offset_; }
  int64_t steps() const { return env_steps_; }  // VecEnv steps taken by this collector
  int obstacles() const { return obstacles_; }   // obstacle count of newly generated scenarios
  const SequenceLayout& layout() const { return layout_; }
  sim::VecEnv& env() { return env_; }
  // Exploration noise std at VecEnv step k (see above).
  double noise_at(int64_t k) const;
  // Probability that an episode starting at VecEnv step k is flown by the expert.
  double expert_share_at(int64_t k) const;
  // Whether world m's current episode is flown by the expert (demonstrations
  // included).
  bool expert_flies(int m) const;

 private:
  bool refresh_policy(bool wait);
  bool flush();
  void label_expert();   // expert_ <- the expert's actions for every flying UAV
  void reset_expert(int env);
  // Prediction network: frames of the worlds' current views, one batch
  // through the predictor, the observations with embeddings.
  void push_frame(size_t row, const sim::LocalView& view);
  void send_frames(size_t row, bool flight_over);  // a GraphSegment into the chunk
  void end_flight(size_t row);
  void predict_all(std::span<const float> flying);  // rows flying (1) get a prediction
  void augment_obs();

  CollectorConfig cfg_;
  ExperienceSink& sink_;
  PolicySource& source_;
  sim::VecEnv env_;
  SequenceLayout layout_;
  std::unique_ptr<ActorModel> model_;
  std::vector<SequenceBuilder> builders_;
  Rng rng_;
  std::vector<int> agents_;
  std::vector<float> hidden_, hidden_before_, action_, alive_, final_alive_;
  std::vector<std::unique_ptr<sim::Policy>> experts_;  // (M) one per world
  std::vector<float> expert_, expert_rec_;             // (M x n x 4), (M x n x recurrent)
  std::vector<char> expert_episode_;                   // (M) episode drawn for the expert
  int expert_rec_size_ = 0;
  // Prediction network (M x n rows, one per UAV of every world).
  std::vector<predict::GraphHistory> histories_;
  std::vector<std::vector<predict::GraphFrame>> flights_;  // each UAV's frames not yet all sent
  std::vector<int> flight_first_;                           // first of them not yet a window start
  std::vector<int> batch_row_;                              // row in batch_, -1 none
  std::optional<predict::WindowBatch> batch_;
  std::vector<float> embedding_;       // rows x L, the latest embedding of each UAV
  std::vector<float> obs_aug_, final_obs_aug_, reward_, next_alive_;
  std::vector<double> goal_dist_;      // each UAV's distance to its final goal slot before the step
  bool predicted_ = false;             // batch_ holds the current frames' output
  ExperienceChunk chunk_;
  int64_t clock_offset_ = 0;  // follow_learner_clock: VecEnv steps other collectors took
  int target_obstacles_ = 0, obstacles_ = 0;  // the world config's count; the curriculum's now
  bool finished_ = false;
  int64_t env_steps_ = 0,  // VecEnv steps (x num_envs world decisions)
          steps_in_chunk_ = 0, since_poll_ = 0;
};

}  // namespace coadm::edgecloud
