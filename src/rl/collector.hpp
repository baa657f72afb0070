// The collecting side (an edge): M vectorized worlds, batched actor inference
// for all their UAVs (torch-free, rl/actor_model), sequence building, and the
// two transport interfaces. It flies the newest published actor, pulling a
// new one every `poll_every` steps; while none is newer it keeps flying the
// one it has.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "rl/actor_model.hpp"
#include "rl/sequence.hpp"
#include "rl/transport.hpp"
#include "sim/vec_env.hpp"

namespace coadm::rl {

struct CollectorConfig {
  int num_envs = 8;
  int threads = 2;              // world stepping threads
  uint64_t seed = 1;
  int chunk_steps = 16;         // VecEnv steps per pushed chunk
  int poll_every = 16;          // VecEnv steps between policy polls
  int64_t random_steps = 0;     // first world decisions (all envs) with uniform actions
  double random_scale = 0.8;    // their range [-s, s] (Table 4 network_noise)
  int hidden = 128;
  int burn_in = 4, length = 8;
};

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

 private:
  bool refresh_policy(bool wait);
  bool flush();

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
  ExperienceChunk chunk_;
  int64_t env_steps_ = 0,  // VecEnv steps (x num_envs world decisions)
          steps_in_chunk_ = 0, since_poll_ = 0;
};

}  // namespace coadm::rl
