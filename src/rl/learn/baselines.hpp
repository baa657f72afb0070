// The learned baselines of the paper on the learner's infrastructure (the
// same sequence items, replay, collector, checkpoints and torch-free actor
// file as COADM; each is a learner and an actor shape). Torch-free header.
//
// Every network reads the normalized local observation plus a one-hot agent
// id through the shared recurrent trunk Linear(in, H) -> ReLU -> GRUCell(H, H)
// (parameters shared across UAVs, burn-in as COADM); centralized parts read
// the normalized global state s. Loss frames t, agents n, flying mask m_{t,n},
// per-UAV rewards R_{t,n} = reward_scale * (r_{t,n} + team_t) (its own reward
// plus the swarm-level team reward of the decision, sim::TeamTerm), nt = 1 - terminal.
//
// Value-based (ValueLearner), actions = rows of the discrete table
// (rl/discrete_actions.hpp), epsilon-greedy behaviour (collector):
//   QMIX: per-agent Q_n(o, .) (plain head), chosen Q_n(o_t, a_t) mixed by the
//     monotonic mixer of rl/nets on s_t;
//     y_t = r_tot,t + gamma nt Mix'(m_{t+1} * Q'_n(o_{t+1}, argmax_a Q_n(o_{t+1}, a)), s_{t+1})
//     (double Q: the online network selects, the target network evaluates),
//     r_tot as COADM (reward_scale (sum or mean of r_n + team)); L = sum_t w_s (Q_tot - y)^2 / frames.
//   MA2D3QN: dueling heads Q = V + A - mean A, independent per-agent double-Q
//     TD on the UAV's own reward, y_{t,n} = R_{t,n} + gamma nt m_{t+1,n}
//     Q'_n(o_{t+1}, argmax Q_n(o_{t+1}, .)); L = sum m w_s (Q_n - y)^2 / decisions;
//     prioritized replay on the item's mean |TD| (the trainer's pool). The
//     neighbour information is the observation's fixed-length block of the k
//     nearest neighbours (sim/observation.hpp), the paper's "information frame".
//
// Deterministic policy gradient (DeterministicLearner), the actor's Gaussian
// head read as a deterministic policy mu_n = tanh(mean) (the torch-free actor
// file is COADM's), Gaussian exploration noise added by the collector:
//   critics Q_k,n(s, a_1..a_n): one per agent (own weights, rl/nets GroupedMlp)
//     on the global state and every UAV's action;
//   y_{t,n} = R_{t,n} + gamma nt m_{t+1,n} min_k Q'_k,n(s_{t+1}, a'_{t+1}),
//     a' from the target actor;
//   L_Q = sum_k sum m w_s (Q_k,n(s_t, a_t) - y)^2 / decisions;
//   L_mu = -sum m Q_1,n(s_t, a_t with a_n <- mu_n(o_t)) / decisions
//          + action_l2 mean |mean|^2 (keeps tanh out of saturation);
//   MATD3: twin critics (k = 1, 2), target policy smoothing
//     a' = clip(tanh(mean') + clip(N(0, policy_noise^2), +-noise_clip), -1, 1),
//     actor and target updates every policy_delay critic updates.
//   MADDPG: one critic per agent (k = 1), a' = tanh(mean'), every update.
// Targets: theta' <- tau theta + (1 - tau) theta'. As in COADM, every loss is
// computed before anything is stepped and a non-finite one skips the batch.
#pragma once

#include <memory>

#include "rl/learn/learner.hpp"

namespace coadm::rl {

class ValueLearner final : public Learner {
 public:
  ValueLearner(const LearnerConfig& cfg, const SequenceLayout& layout);  // algo qmix | ma2d3qn
  ~ValueLearner() override;
  UpdateStats update(std::span<const float> items, std::span<const float> weights,
                     const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                     std::span<float> td, const UpdateOptions& options = {}) override;
  void export_actor(ActorModel& model) const override;
  ActorShape actor_shape() const override;

 private:
  ArchiveParts archive() const override;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class DeterministicLearner final : public Learner {
 public:
  DeterministicLearner(const LearnerConfig& cfg, const SequenceLayout& layout);  // matd3 | maddpg
  ~DeterministicLearner() override;
  UpdateStats update(std::span<const float> items, std::span<const float> weights,
                     const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                     std::span<float> td, const UpdateOptions& options = {}) override;
  void export_actor(ActorModel& model) const override;
  ActorShape actor_shape() const override;
  // For tests: a checksum of the target networks only (they move with the
  // delayed actor updates of MATD3).
  double target_checksum() const;

 private:
  ArchiveParts archive() const override;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace coadm::rl
