// Training configuration (Table 4 of the paper plus what the table leaves
// out), loaded from configs/train/*.yaml. Table 4's names are kept as keys so
// the file reads against the paper. No libtorch here: this header is shared
// by the simulator-side tools and the learner.
#pragma once

#include <cstdint>
#include <string>

#include "sim/config.hpp"

namespace coadm::rl {

// Budget presets: `paper` is Table 4; `demo` runs in minutes, `smoke` in seconds.
enum class Preset { kPaper, kDemo, kSmoke };
const char* to_string(Preset p);
Preset preset_from_string(const std::string& s);  // throws UserError

struct TrainConfig {
  // --- Table 4 ---
  double actor_learning_rate = 3e-4;
  double critic_learning_rate = 3e-4;
  double alpha_learning_rate = 3e-4;
  int agent_num = 7;
  int safety_buffer = 50000;   // safe-sample pool capacity [transitions]
  int danger_buffer = 50000;   // danger-sample pool capacity [transitions]
  double network_noise = 0.8;  // exploration noise scale
  int rnn_hidden_dim = 128;
  int qmix_hidden_dim = 128;
  double gamma = 0.99;
  double entropy = 0.2;        // initial temperature alpha
  int64_t episodes = 60000;
  double net_update_rate = 0.001;  // tau of the soft target updates
  int64_t stepsize = 3000000;      // max environment steps of one experiment
  double simulation_stepsize = 0.01;  // [s], must equal the world's sim_dt_s

  // --- not in Table 4 ---
  int critic_hidden_dim = 128; // width of the twin utility critics (two layers)
  int batch_size = 256;        // transitions per update (batch_size / sequence_length sequences)
  int sequence_length = 8;     // decisions per training sequence
  int burn_in = 4;             // GRU warm-up decisions before the loss
  double danger_share = 0.3;   // fraction of each batch from the danger pool
  int num_envs = 8;            // vectorized worlds collecting experience
  int threads = 2;             // collection threads
  uint64_t seed = 1;
  double replay_ratio = 8.0;       // at most this many sampled per collected transition
                                   // (the learner waits for data above it)
  int64_t learning_starts = 2000;  // transitions in the pool before the first update
  int64_t random_steps = 1000;     // first world decisions with uniform actions in
                                   // [-network_noise, network_noise] (exploration warm-up)
  int publish_every = 10;          // learner updates between actor publications
  int64_t eval_every = 20000;      // world decisions between evaluations (0: only at the end)
  int eval_episodes = 10;          // deterministic evaluation episodes on fixed seeds
  double checkpoint_every_s = 300; // wall seconds between checkpoints
  double log_every_s = 5;          // wall seconds between CSV log rows
  double target_entropy = -4.0;    // per agent (Eq. 13); -action_dim
  double reward_scale = 1.0;       // r_tot = reward_scale * mean over UAVs of r_n
  double grad_clip = 10.0;         // max gradient norm (actor and critic)
  std::string device = "auto";     // auto (CUDA when libtorch sees one, else CPU) | cpu | cuda
  int learner_threads = 1;         // torch intra-op threads of the learner
  bool dual_pool = true;           // false: one prioritized pool (ablation)
  bool save_replay = false;        // keep the experience pool in checkpoints (large:
                                   // capacity x sequence floats)
  double max_minutes = 0;          // wall-clock budget (0: none)

  // World the policy is trained in (airframe and scenario files).
  std::string airframe = "multirotor";   // name or YAML path
  std::string scenario = "forest";       // name or YAML path
  std::string source = "(defaults)";
};

// Loads a training YAML; `preset` scales the budget (episodes, stepsize,
// buffers) of the paper values down for demo and smoke runs.
TrainConfig load_train_config(const std::string& file, Preset preset = Preset::kPaper);
void apply_preset(TrainConfig& c, Preset p);
// Checks the training config against the world it trains in (agent count,
// simulation step); throws ConfigError naming the key.
void validate(const TrainConfig& t, const sim::WorldConfig& w);

}  // namespace coadm::rl
