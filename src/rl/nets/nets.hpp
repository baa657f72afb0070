// COADM networks (DESIGN.md section 4), libtorch modules as Impl + TORCH_MODULE.
//
// Actor: parameters shared across UAVs; input = z-score-normalized local
// observation (normalization outside) concatenated with a one-hot agent id;
// Linear(in, H) -> ReLU -> GRUCell(H, H) -> Linear(H, 2A) giving the mean and
// log standard deviation (clamped to [-5, 2]) of a Gaussian over u; the
// action is a = tanh(u) (soft actor-critic). H = rnn_hidden_dim (128).
//   log pi(a) = log N(u; mu, sigma) - sum_k log(1 - tanh(u_k)^2)
// with the stable form log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)).
//
// Utility critic: Q_n(o_n, id_n, a_n), an MLP 256-256-1 on the concatenation,
// shared across agents; two of them form the twin critics.
//
// Mixer (QMIX): Q_tot = elu(q^T W1(s) + b1(s)) W2(s) + V(s), with
// W1 = |hyper_w1(s)| (n x E), W2 = |hyper_w2(s)| (E x 1), b1 = hyper_b1(s),
// V = Linear(s, E) -> ReLU -> Linear(E, 1); E = qmix_hidden_dim (128).
// Non-negative weights and a monotone activation make Q_tot monotone in
// every q_n.
#pragma once

#include <torch/torch.h>

#include "rl/actor_model.hpp"

namespace coadm::rl {

struct ActorOutput {
  torch::Tensor mean, log_std, hidden;  // (B, A), (B, A), (B, H)
};

struct ActorSample {
  torch::Tensor action;    // tanh(u), (B, A)
  torch::Tensor log_prob;  // (B, 1)
};

class ActorImpl : public torch::nn::Module {
 public:
  ActorImpl(int64_t obs_dim, int64_t n_agents, int64_t hidden = 128, int64_t action_dim = 4);
  // obs (B, obs_dim), agent ids (B) int64, hidden (B, H).
  ActorOutput forward(const torch::Tensor& obs, const torch::Tensor& agent, const torch::Tensor& hidden);
  torch::Tensor initial_hidden(int64_t batch) const;
  int64_t hidden_size() const { return hidden_; }

 private:
  int64_t obs_dim_, n_agents_, hidden_, action_dim_;
  torch::nn::Linear in_{nullptr}, out_{nullptr};
  torch::nn::GRUCell gru_{nullptr};
};
TORCH_MODULE(Actor);

// Reparameterized tanh-Gaussian sample (deterministic: a = tanh(mean)).
ActorSample sample_tanh_gaussian(const torch::Tensor& mean, const torch::Tensor& log_std,
                                 bool deterministic = false);
// log pi(a) for the pre-tanh value u (B, A) -> (B, 1).
torch::Tensor tanh_gaussian_log_prob(const torch::Tensor& u, const torch::Tensor& mean,
                                     const torch::Tensor& log_std);

class UtilityCriticImpl : public torch::nn::Module {
 public:
  UtilityCriticImpl(int64_t obs_dim, int64_t n_agents, int64_t action_dim = 4, int64_t width = 256);
  // (B, obs_dim), (B) ids, (B, A) -> (B, 1)
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& agent, const torch::Tensor& action);

 private:
  int64_t n_agents_;
  torch::nn::Sequential net_{nullptr};
};
TORCH_MODULE(UtilityCritic);

class MixerImpl : public torch::nn::Module {
 public:
  MixerImpl(int64_t n_agents, int64_t state_dim, int64_t embed = 128);
  // q (B, n), state (B, state_dim) -> Q_tot (B, 1)
  torch::Tensor forward(const torch::Tensor& q, const torch::Tensor& state);

 private:
  int64_t n_, embed_;
  torch::nn::Linear w1_{nullptr}, b1_{nullptr}, w2_{nullptr};
  torch::nn::Sequential v_{nullptr};
};
TORCH_MODULE(Mixer);

// Recurrent per-agent Q-network of the value-based baselines (QMIX,
// MA2D3QN), parameters shared across UAVs: the actor's trunk (Linear(in, H)
// -> ReLU -> GRUCell(H, H), in = obs + one-hot id) and K Q-values over the
// discrete table (rl/discrete_actions.hpp). Plain: Linear(H, K) ("out").
// Dueling (MA2D3QN): a value stream V = Linear(H, 1) and an advantage stream
// A = Linear(H, K), Q_k = V + A_k - mean_j A_j (identifiable aggregation).
struct QOutput {
  torch::Tensor q, hidden;  // (B, K), (B, H)
};

class RecurrentQImpl : public torch::nn::Module {
 public:
  RecurrentQImpl(int64_t obs_dim, int64_t n_agents, int64_t hidden, int64_t actions, bool dueling);
  QOutput forward(const torch::Tensor& obs, const torch::Tensor& agent, const torch::Tensor& hidden);
  // The dueling head's streams for GRU output h (tests): V (B, 1) and A (B, K).
  std::pair<torch::Tensor, torch::Tensor> streams(const torch::Tensor& h);
  bool dueling() const { return dueling_; }
  int64_t actions() const { return actions_; }

 private:
  int64_t n_agents_, actions_;
  bool dueling_;
  torch::nn::Linear in_{nullptr}, out_{nullptr}, value_{nullptr}, advantage_{nullptr};
  torch::nn::GRUCell gru_{nullptr};
};
TORCH_MODULE(RecurrentQ);

// G independent MLPs evaluated as one batched product (MADDPG's and MATD3's
// centralized critics: one per agent, each its own weights): in -> width ->
// ReLU -> width -> ReLU -> out. x (G, B, in) -> (G, B, out). Initialized as
// torch's Linear (uniform +-1/sqrt(fan_in)).
class GroupedMlpImpl : public torch::nn::Module {
 public:
  GroupedMlpImpl(int64_t groups, int64_t in, int64_t width, int64_t out);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::Tensor w1_, b1_, w2_, b2_, w3_, b3_;
};
TORCH_MODULE(GroupedMlp);

// Exports a Q-network into a torch-free model with a Q head (shape.q_actions
// = K): the trunk as is; a dueling head is folded into one output layer,
// W_k = W_V + W_A,k - mean_j W_A,j (and the same for the biases), which gives
// the same Q-values.
void export_q_weights(RecurrentQImpl& q, ActorModel& model);

// Copies an actor's weights into the torch-free deployed model (same shape;
// the normalizer and meta fields of `model` are left as they are).
void export_actor_weights(ActorImpl& actor, ActorModel& model);

// Soft target update theta_target <- tau theta + (1 - tau) theta_target.
void soft_update(torch::nn::Module& target, const torch::nn::Module& source, double tau);

}  // namespace coadm::rl
