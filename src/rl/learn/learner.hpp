// The learners of `coadm train --algo` behind one interface (Learner), and
// the COADM learner (DESIGN.md section 4): multi-agent soft actor-critic with
// twin per-agent utilities mixed by a monotonic QMIX mixer, per-agent
// temperatures, target networks. libtorch lives only in learner.cpp; this
// header is torch-free (pimpl) so the trainer and CLI compile fast.
//
// One update on a batch of S sequence items (rl/sequence.hpp), loss frames
// t = burn_in .. burn_in + length - 1, agents n, alive mask m_{t,n}:
//   GRU unroll: h <- h0 (stored); frames < burn_in without gradients; padding
//     frames keep h. a~_t, log pi_t from the tanh-Gaussian at every frame >= burn_in.
//   Critic (Eq. 12): Q^k_tot,t = Mix_k(m_t * Q^k(o_t, a_t), s_t), k = 1, 2;
//     r_tot,t = reward_scale * (sum_n r_{t,n} + team_t)   (team_reward "sum", the paper), or
//               reward_scale * ((1/n) sum_n r_{t,n} + team_t)   ("mean"),
//     team_t the swarm-level reward of the decision (formation shape, UAV-UAV
//     conflicts, the swarm's arrival: sim/reward.hpp team_reward_terms);
//     V_{t+1} = min_k Mix'_k(m_{t+1} * Q'^k(o_{t+1}, a~_{t+1}), s_{t+1})
//               - w_e sum_n alpha_n m_{t+1,n} log pi_n(a~_{t+1,n})
//     with w_e = 1 for "sum" and 1/n for "mean": the entropies aggregate as
//     the rewards do, so each UAV's entropy weighs against its own share of Q_tot
//     y_t = r_tot,t + gamma (1 - terminal_t) V_{t+1}
//     L_Q = sum_t,s step_ok w_s sum_k (Q^k_tot - y)^2 / sum step_ok   (w_s: IS weight)
//   Actor (Eq. 11): L_pi = mean over loss frames of
//     w_e sum_n alpha_n m_n log pi_n(a~_n) - min_k Mix_k(m * Q^k(o, a~), s)
//   Behaviour cloning (a speed lever, only with expert labels and bc_weight w > 0):
//     L_bc = sum over loss frames and flying UAVs of |tanh(mu_n) - a_expert,n|^2
//            / (number of those UAV decisions)
//     the actor minimizes L_pi / max(1, mean |Q_tot|) + w L_bc (TD3+BC's scaling
//     keeps w meaningful whatever the reward scale). Without expert labels: L_pi alone.
//   Behaviour-cloning warm start (bc_only): the actor alone minimizes L_bc; no
//     critic, temperature or target work (cheap), no TD priorities (td_valid false).
//   Temperature (Eq. 13): L_alpha = -mean over alive agents of
//     log alpha_n (log pi_n + target_entropy)
//   Local credit (section 5, Eq. 7-8; credit_weight w_c > 0): per frame the
//     UAVs' own rewards R_n = reward_scale * r_{t,n} (divided by n for "mean", so
//     sum_n R_n = r_tot - reward_scale team_t: the team term is the surplus), their
//     values V_n = min_k Q'^k_n(o'_n, a~'_n) - w_e alpha_n log pi_n
//     (0 for UAVs not flying at t+1) and c_n = Q^1_n(o_n, a_n) - gamma (1 - terminal) V_n
//     give the per-UAV rewards r_n of rl/credit (Lagrangian relaxation, weight rho);
//     L_local = sum over flying UAVs and k of w_s (Q^k_n(o_n, a_n) - (r_n + gamma (1 -
//     terminal) V_n))^2 / (number of UAV decisions), and the critics minimize
//     L_Q + w_c L_local (both credits: r_tot for Q_tot, r_n for each Q_n).
//   TD priority of item s (Eq. 3): mean over its loss frames of |Q^1_tot - y|.
//   Targets: theta' <- tau theta + (1 - tau) theta' after every update.
// Every loss is computed before anything is stepped (the actor through the
// critics as they were before this update); a non-finite loss skips the whole
// batch: no network, temperature or target changes, and it is counted.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "rl/actor_model.hpp"
#include "rl/normalizer.hpp"
#include "rl/sequence.hpp"
#include "rl/train_config.hpp"

namespace coadm::rl {

struct ArchiveParts;  // rl/learn/torch_common.hpp

struct LearnerConfig {
  std::string algo = "coadm";    // coadm | qmix | ma2d3qn | matd3 | maddpg
  double actor_lr = 3e-4, critic_lr = 3e-4, alpha_lr = 3e-4;
  double gamma = 0.99;
  int n_step = 1;                // TD targets over n decisions (torch_common.hpp n_step_targets)
  double tau = 0.001;
  double initial_alpha = 0.2;
  double target_entropy = -4.0;  // per agent; default -action_dim
  double reward_scale = 1.0;
  bool team_sum = false;         // r_tot sums the UAVs' rewards (the paper) instead of averaging
  double credit_weight = 0.0;    // weight of the local TD loss on each Q_n (0: off)
  double credit_rho = 2.0;       // rho of the credit allocation (rl/credit/credit.hpp)
  double grad_clip = 10.0;
  int qmix_hidden = 128;
  int critic_width = 128;
  // TD3 (matd3): target policy smoothing noise and its clip, actor updates
  // every policy_delay critic updates (maddpg: 1, no smoothing).
  double policy_noise = 0.2, noise_clip = 0.5;
  int policy_delay = 2;
  double action_l2 = 1e-3;       // matd3/maddpg: weight of mean |pre-tanh action|^2 in the actor loss
  std::string device = "cpu";    // cpu | cuda | auto
  int threads = 1;               // torch intra-op threads
  uint64_t seed = 1;
};

struct UpdateStats {
  bool skipped = false;
  double critic_loss = 0, actor_loss = 0, alpha_loss = 0;
  double alpha_mean = 0, entropy = 0, q_mean = 0, td_mean = 0;
  double bc_loss = 0;  // behaviour-cloning loss (0 without expert labels)
  bool td_valid = true;     // td holds new priorities (false in the warm start)
  double local_loss = 0;    // local credit TD loss (0 when off)
  double credit_spread = 0; // mean |r_n - R_n| of the allocation (0 when off)
  double credit_local = 0;  // mean |R_n| it is measured against (0 when off)
  double team_reward = 0;   // mean swarm-level term reward_scale team_t over the loss frames
};

// Per-update settings the trainer schedules.
struct UpdateOptions {
  double bc_weight = 0.0;  // weight of L_bc (needs layout.expert)
  bool bc_only = false;    // warm start: the actor minimizes L_bc, nothing else trains
  double lr_scale = 1.0;   // factor on every configured learning rate (the schedule's)
};

// What a learning algorithm is to the trainer: updates on batches of
// sequence items, an exported torch-free actor, a checkpointable state.
class Learner {
 public:
  virtual ~Learner() = default;
  Learner() = default;
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // items: count x layout.size() floats; weights: count IS weights; the
  // normalizers turn raw observations/states into network inputs. Writes
  // each item's new TD priority into td (count) unless the batch is skipped.
  virtual UpdateStats update(std::span<const float> items, std::span<const float> weights,
                             const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                             std::span<float> td, const UpdateOptions& options = {}) = 0;

  // Copies the actor's weights into a torch-free model of actor_shape().
  virtual void export_actor(ActorModel& model) const = 0;
  virtual ActorShape actor_shape() const = 0;
  // Per-agent temperatures alpha_n (empty for algorithms without them).
  virtual std::vector<double> alphas() const { return {}; }

  // Networks, targets, optimizers and counters as bytes (torch archive of archive()).
  std::string save() const;
  // Throws UserError naming origin when the bytes do not fit this learner
  // (another algorithm or shape).
  void load(const std::string& bytes, const std::string& origin);
  std::string device() const;
  // For tests: a checksum over every parameter, target and loose tensor.
  double parameter_checksum() const;
  // For tests: one checksum per network of the checkpoint (actor, critics,
  // mixers, their targets: the archive's module names).
  std::map<std::string, double> module_checksums() const;

  uint64_t updates() const { return updates_; }
  uint64_t skipped() const { return skipped_; }
  // For tests: forces the next update's critic (or actor) loss to be NaN.
  void inject_nan_for_test(bool actor = false) { (actor ? inject_nan_actor_ : inject_nan_) = true; }

 protected:
  // What a checkpoint holds: shape, algorithm, modules, optimizers, loose
  // tensors and the device (rl/learn/torch_common.hpp).
  virtual ArchiveParts archive() const = 0;
  uint64_t updates_ = 0, skipped_ = 0;
  bool inject_nan_ = false, inject_nan_actor_ = false;
};

// The learner of cfg.algo (one of algorithms(), rl/train_config.hpp;
// rl/learn/baselines.hpp has the four baselines).
std::unique_ptr<Learner> make_learner(const LearnerConfig& cfg, const SequenceLayout& layout);

class CoadmLearner final : public Learner {
 public:
  CoadmLearner(const LearnerConfig& cfg, const SequenceLayout& layout);
  ~CoadmLearner() override;

  UpdateStats update(std::span<const float> items, std::span<const float> weights,
                     const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                     std::span<float> td, const UpdateOptions& options = {}) override;
  void export_actor(ActorModel& model) const override;
  ActorShape actor_shape() const override;
  std::vector<double> alphas() const override;

 private:
  ArchiveParts archive() const override;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadm::rl
