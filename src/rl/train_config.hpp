// Training configuration (Table 4 of the paper plus what the table leaves
// out), loaded from configs/train/*.yaml. Table 4's names are kept as keys so
// the file reads against the paper. No libtorch here: this header is shared
// by the simulator-side tools and the learner.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sim/config.hpp"

namespace coadm::rl {

// Budget presets: `paper` is Table 4; `demo` runs in minutes, `smoke` in seconds.
enum class Preset { kPaper, kDemo, kSmoke };
const char* to_string(Preset p);
Preset preset_from_string(const std::string& s);  // throws UserError

// The algorithms of `coadm train --algo`: COADM and the four learned
// baselines of the paper (rl/learn/baselines.hpp).
const std::vector<std::string>& algorithms();
// Throws UserError naming the algorithm and listing the known ones.
void check_algorithm(const std::string& algo);
// The configuration `coadm train --algo A` uses without --config:
// configs/train/A.yaml (one recipe for both airframes; --uav picks one),
// looked up from the working directory and then from the source tree;
// UserError when neither has it.
std::string default_train_config(const std::string& algo);
// A file of the project (e.g. "configs/scenarios/tiny.yaml") from the working
// directory, else from the source tree; UserError when neither has it.
std::string find_project_file(const std::string& rel);
// QMIX and MA2D3QN act on the discrete table (rl/discrete_actions.hpp).
bool is_value_based(const std::string& algo);

struct TrainConfig;
// The learning-rate factor of the schedule (lr_decay_*) after env_steps world
// decisions: 1 before lr_decay_from, lr_final_scale from lr_decay_from + lr_decay_steps.
double learning_rate_scale_at(const TrainConfig& c, int64_t env_steps);

struct TrainConfig {
  std::string algo = "coadm";  // coadm | qmix | ma2d3qn | matd3 | maddpg
  // --- Table 4 ---
  double actor_learning_rate = 3e-4;
  double critic_learning_rate = 3e-4;
  double alpha_learning_rate = 3e-4;
  int agent_num = 7;
  int safety_buffer = 50000;   // safe-sample pool capacity [transitions]
  int danger_buffer = 50000;   // danger-sample pool capacity [transitions]
  double network_noise = 0.8;  // exploration noise: std of the zero-mean Gaussian noise the
                               // collector adds to every behaviour action (in [-1, 1], then
                               // clipped), on top of the policy's own sampling, decaying
                               // linearly to 0 over noise_decay_steps world decisions
  bool policy_sampling = true; // behaviour actions sample the actor's tanh-Gaussian (SAC);
                               // false: its deterministic action tanh(mean), explored by
                               // network_noise alone
  int rnn_hidden_dim = 128;
  int qmix_hidden_dim = 128;
  double gamma = 0.99;
  int n_step = 1;              // lever: TD targets over n decisions (1: the paper's one-step;
                               // at most sequence_length)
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
  int64_t random_steps = 1000;     // first world decisions with uniform actions in [-1, 1]
                                   // (exploration warm-up; not used while demo_steps run)
  int64_t noise_decay_steps = 200000;  // world decisions over which network_noise decays to 0
                                       // (0: constant)
  // Learning-rate schedule (a lever beyond the paper, for every learning
  // algorithm): the actor's, critics' and temperature's rates hold until
  // lr_decay_from world decisions, then fall linearly to lr_final_scale times
  // their value over lr_decay_steps decisions and stay there (0 steps: off).
  int64_t lr_decay_from = 0;
  int64_t lr_decay_steps = 0;
  double lr_final_scale = 1.0;
  double actor_ema = 0.0;          // decay per update of an exponential average of the actor's
                                   // weights, evaluated beside the live actor at every evaluation
                                   // (eval.csv ema_*; actor_best.pt is the better of the two,
                                   // actor_ema.pt the last average). 0: off. Collection always
                                   // flies the live actor.
  int publish_every = 10;          // learner updates between actor publications
  int64_t eval_every = 20000;      // world decisions between evaluations (0: only at the end)
  int eval_episodes = 10;          // deterministic evaluation episodes on fixed seeds
  double checkpoint_every_s = 300; // wall seconds between checkpoints
  double log_every_s = 5;          // wall seconds between CSV log rows
  double target_entropy = -4.0;    // per agent (Eq. 13); -action_dim
  double reward_scale = 1.0;       // r_tot = reward_scale * (sum or mean over UAVs of r_n)
  std::string team_reward = "mean";  // how r_tot aggregates the UAVs' rewards: "sum" (the
                                     // paper's Eq. 7) or "mean" (scale independent of n)
  double grad_clip = 10.0;         // max gradient norm (actor and critic)
  std::string device = "auto";     // auto (CUDA when libtorch sees one, else CPU) | cpu | cuda
  int learner_threads = 1;         // torch intra-op threads of the learner (beside its two halves: 1 on 2 cores)
  bool dual_pool = true;           // false: one prioritized pool (ablation)
  double credit_weight = 1.0;      // hybrid credit allocation (section 5): weight of the local
                                   // TD loss on each utility Q_n with its allocated reward r_n
                                   // (0: off, the ablation)
  double credit_rho = 2.0;         // rho of the allocation: weight of |r_n - R_n| (rl/credit)
  // Environment-information prediction network (section 5, rl/predict): per
  // UAV a graph of what it senses and hears, a window of predictor_window
  // frames, GCN + LSTM, trained online beside the actor-critic.
  bool predictor = false;
  int predictor_window = 8;            // T frames
  int predictor_horizon = 1;           // H: decisions ahead it predicts
  int predictor_gcn_hidden = 32;       // G
  int predictor_lstm_hidden = 32;      // L: the node embedding size
  double predictor_learning_rate = 1e-3;
  int predictor_buffer = 8192;         // windows kept for its training (FIFO)
  int predictor_batch = 32;            // windows per step
  int predictor_every = 1;             // learner updates per predictor step
  std::string predictor_reward = "predicted";  // predicted (the paper) | actual | blend
  double predictor_reward_blend = 0.5; // beta of blend (rl/predict/predicted_reward.hpp)
  bool predictor_embedding = true;     // the self node's embedding extends the actor's and
                                       // the critics' observation
  // --- the baselines (rl/learn/baselines.hpp); COADM ignores these ---
  double epsilon_start = 1.0;      // qmix, ma2d3qn: epsilon-greedy behaviour, from epsilon_start
  double epsilon_final = 0.05;     // to epsilon_final, linearly over
  int64_t epsilon_decay_steps = 100000;  // world decisions (0: epsilon_final throughout)
  double policy_noise = 0.2;       // matd3: target policy smoothing noise std
  double noise_clip = 0.5;         // matd3: its clip
  int policy_delay = 2;            // matd3: critic updates per actor and target update
  double action_l2 = 1e-3;         // matd3, maddpg: weight of |pre-tanh action|^2 in the actor loss
  bool prioritized_replay = true;  // false: uniform sampling from the pool (priority exponent 0)
  bool save_replay = false;        // keep the experience pool in checkpoints (large:
                                   // capacity x sequence floats)
  double max_minutes = 0;          // wall-clock budget (0: none)
  // Curriculum over obstacle density (a lever beyond the paper; no planner in
  // it): the training worlds' obstacle count ramps linearly from
  // curriculum_obstacles to the scenario's over curriculum_steps world
  // decisions (-1: off, the scenario's count throughout). Validation and
  // evaluation always fly the scenario's count.
  int curriculum_obstacles = -1;
  int64_t curriculum_steps = 0;

  // --- speed levers beyond the paper (all off by default: the paper-faithful
  // configuration). A classical planner of the evaluation registry labels every
  // collected decision with the action it would take on the same local
  // observation (decentralized, like the actor):
  std::string expert = "none";     // none | apfcp | appatt | orca | pico
  int64_t demo_steps = 0;          // first world decisions flown by the expert (its actions plus
                                   // the exploration noise): demonstrations into the pools
  double expert_share = 0.0;       // after the demonstrations, the probability that an episode is
                                   // flown by the expert (DAgger mixing: the pools keep expert
                                   // experience, the labels cover the actor's own states)
  int64_t expert_share_decay_steps = 0;  // world decisions of its linear decay to 0 (0: constant)
  double bc_weight = 0.0;          // weight of the behaviour-cloning term of the actor loss:
                                   // mean over flying UAVs of |tanh(mean) - a_expert|^2
  double bc_final_weight = 0.0;    // the weight after bc_decay_steps
  int64_t bc_decay_steps = 0;      // world decisions of the linear decay (0: bc_weight throughout)
  int64_t bc_pretrain_updates = 0; // first updates train the actor by behaviour cloning alone
                                   // (warm start: no critic work, several times cheaper)

  // World the policy is trained in (airframe and scenario files).
  std::string airframe = "multirotor";   // name or YAML path
  std::string scenario = "forest";       // name or YAML path
  std::string source = "(defaults)";
  std::vector<std::string> ablated;  // parts turned off by apply_ablation (run.json)
};

// The method a configuration trains, as evaluations and reports name it: the
// algorithm, or algorithm + "-bc" when a planner's actions take part in the
// training (expert not "none": demonstrations, labels, behaviour cloning),
// e.g. coadm-bc, "COADM distilled from PICO".
std::string method_name(const TrainConfig& c);

// Loads a training YAML; `preset` scales the budget (episodes, stepsize,
// buffers) of the paper values down for demo and smoke runs. One file holds a
// recipe for every airframe; `uav` (a name or an airframe YAML; empty: the
// file's `airframe:`) picks the airframe, and with it the file's
// per_airframe block of that type, whose keys replace the file's:
//
//   airframe: multirotor          # the default airframe
//   scenario: ../scenarios/forest.yaml
//   per_airframe:
//     multirotor: {airframe: ../airframes/multirotor.yaml, scenario: ...}
//     fixedwing:  {airframe: ../airframes/fixedwing.yaml}
//
// A file may start from another (`base: coadm.yaml`, relative to the file):
// the base's keys, then this file's (per_airframe merged by airframe type).
// Relative paths are relative to the file that names them. ConfigError for an
// unknown key, a bad value, an unknown airframe type or a base cycle.
TrainConfig load_train_config(const std::string& file, Preset preset = Preset::kPaper,
                              const std::string& uav = "");
// The file as load_train_config reads it for airframe `uav`: its bases and
// the airframe's block applied, paths resolved, as YAML text. What a run's
// identity hashes (a change in a base changes it; the file's comments do not).
std::string resolved_train_yaml(const std::string& file, const std::string& uav = "");
void apply_preset(TrainConfig& c, Preset p);
// What an ablation can turn off (`coadm train --ablate`, one arm each in
// `coadm experiment ablation`). The paper's parts (paper_parts(), the
// experiment's default):
//   predictor  no prediction network (predictor = false: world rewards, no embedding)
//   credit     hybrid credit allocation: credit_weight = 0 (global TD loss only)
//   dual-pool  one prioritized pool instead of the safe and danger pools (dual_pool = false)
// and the planner-free recipe's levers beyond the paper (lever_parts()):
//   curriculum      no curriculum over obstacle density (curriculum_steps = 0)
//   noise-schedule  Table 4's network noise as it is: 0.8, constant
//   team-mean       the team reward summed over the UAVs (the paper's Eq. 7)
//   n-step          one-step TD targets (n_step = 1)
//   weight-average  no averaged actor (actor_ema = 0)
// A lever that changes a value rather than removing something (the
// formation weights, the pools' size) is an arm of its own YAML (--arm).
const std::vector<std::string>& paper_parts();
const std::vector<std::string>& lever_parts();
const std::vector<std::string>& ablation_parts();  // both
// Turns the named parts off (each at most once); throws UserError naming an
// unknown part and the known ones.
void apply_ablation(TrainConfig& c, const std::vector<std::string>& parts);

// Checks the training config against the world it trains in (agent count,
// simulation step); throws ConfigError naming the key.
void validate(const TrainConfig& t, const sim::WorldConfig& w);

}  // namespace coadm::rl
