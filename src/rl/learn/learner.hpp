// The COADM learner (DESIGN.md section 4): multi-agent soft actor-critic with
// twin per-agent utilities mixed by a monotonic QMIX mixer, per-agent
// temperatures, target networks. libtorch lives only in learner.cpp; this
// header is torch-free (pimpl) so the trainer and CLI compile fast.
//
// One update on a batch of S sequence items (rl/sequence.hpp), loss frames
// t = burn_in .. burn_in + length - 1, agents n, alive mask m_{t,n}:
//   GRU unroll: h <- h0 (stored); frames < burn_in without gradients; padding
//     frames keep h. a~_t, log pi_t from the tanh-Gaussian at every frame >= burn_in.
//   Critic (Eq. 12): Q^k_tot,t = Mix_k(m_t * Q^k(o_t, a_t), s_t), k = 1, 2;
//     r_tot,t = reward_scale * (1/n) sum_n r_{t,n};
//     V_{t+1} = min_k Mix'_k(m_{t+1} * Q'^k(o_{t+1}, a~_{t+1}), s_{t+1})
//               - sum_n alpha_n m_{t+1,n} log pi_n(a~_{t+1,n})
//     y_t = r_tot,t + gamma (1 - terminal_t) V_{t+1}
//     L_Q = sum_t,s step_ok w_s sum_k (Q^k_tot - y)^2 / sum step_ok   (w_s: IS weight)
//   Actor (Eq. 11): L_pi = mean over loss frames of
//     sum_n alpha_n m_n log pi_n(a~_n) - min_k Mix_k(m * Q^k(o, a~), s)
//   Temperature (Eq. 13): L_alpha = -mean over alive agents of
//     log alpha_n (log pi_n + target_entropy)
//   TD priority of item s (Eq. 3): mean over its loss frames of |Q^1_tot - y|.
//   Targets: theta' <- tau theta + (1 - tau) theta' after every update.
// A non-finite loss skips the whole batch (nothing is stepped) and is counted.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "rl/actor_model.hpp"
#include "rl/normalizer.hpp"
#include "rl/sequence.hpp"

namespace at {
class Tensor;
}

namespace coadm::rl {

struct LearnerConfig {
  double actor_lr = 3e-4, critic_lr = 3e-4, alpha_lr = 3e-4;
  double gamma = 0.99;
  double tau = 0.001;
  double initial_alpha = 0.2;
  double target_entropy = -4.0;  // per agent; default -action_dim
  double reward_scale = 1.0;
  double grad_clip = 10.0;
  int qmix_hidden = 128;
  int critic_width = 128;
  std::string device = "cpu";    // cpu | cuda | auto
  int threads = 1;               // torch intra-op threads
  uint64_t seed = 1;
};

struct UpdateStats {
  bool skipped = false;
  double critic_loss = 0, actor_loss = 0, alpha_loss = 0;
  double alpha_mean = 0, entropy = 0, q_mean = 0, td_mean = 0;
};

class Learner {
 public:
  Learner(const LearnerConfig& cfg, const SequenceLayout& layout);
  ~Learner();
  Learner(const Learner&) = delete;
  Learner& operator=(const Learner&) = delete;

  // items: count x layout.size() floats; weights: count IS weights; the
  // normalizers turn raw observations/states into network inputs. Writes
  // each item's new TD priority into td (count) unless the batch is skipped.
  UpdateStats update(std::span<const float> items, std::span<const float> weights,
                     const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                     std::span<float> td);

  // Copies the actor's weights into a torch-free model of the same shape.
  void export_actor(ActorModel& model) const;
  ActorShape actor_shape() const;
  // Per-agent temperatures alpha_n.
  std::vector<double> alphas() const;

  // Networks, targets, optimizers and temperatures as bytes (torch archive).
  std::string save() const;
  // Throws UserError naming origin when the bytes do not fit this learner.
  void load(const std::string& bytes, const std::string& origin);

  uint64_t updates() const { return updates_; }
  uint64_t skipped() const { return skipped_; }
  std::string device() const;

  // For tests: forces the next update's critic loss to be NaN.
  void inject_nan_for_test() { inject_nan_ = true; }

 private:
  struct Impl;
  at::Tensor shape_tensor() const;
  std::unique_ptr<Impl> impl_;
  uint64_t updates_ = 0, skipped_ = 0;
  bool inject_nan_ = false;
};

}  // namespace coadm::rl
