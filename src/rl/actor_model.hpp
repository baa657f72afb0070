// The deployed COADM actor, torch-free: the shared GRU tanh-Gaussian actor of
// rl/nets evaluated in plain C++ (vectorized), plus the observation normalizer it was
// trained with. Edges (collection), the evaluation harness and the onboard
// module run this; the learner trains the libtorch twin and exports into it.
//
// Forward for a batch of B agent rows (the same arithmetic as ActorImpl):
//   z  = clip((o - mean) / sqrt(var + eps), -5, 5)         (RunningNormalizer)
//   x  = relu(W_in [z, onehot(id)] + b_in)                 (H)
//   r  = sigmoid(W_ir x + b_ir + W_hr h + b_hr)
//   u  = sigmoid(W_iz x + b_iz + W_hz h + b_hz)            (update gate)
//   c  = tanh(W_in' x + b_in' + r * (W_hn h + b_hn))
//   h' = (1 - u) c + u h                                   (torch GRUCell)
//   [mean, log_std] = W_out h' + b_out, log_std clamped to [-5, 2]
//   action = tanh(mean) (deterministic) or tanh(mean + exp(log_std) N(0, 1))
//
// Parameters are stored flat in torch's parameter order (encoder.weight, encoder.bias,
// gru.weight_ih, gru.weight_hh, gru.bias_ih, gru.bias_hh, out.weight,
// out.bias; matrices row-major out x in).
//
// Evaluation: each linear layer y = b + W x runs over all B rows at once
// against a transposed copy of W (in x out, made when the parameters are
// set), in register tiles of up to 4 rows, with 4-float (SSE) or 8-float
// (AVX2, chosen at run time) vectors; every output sums
// b + x_0 w_0 + x_1 w_1 + ... in input order, lane by lane (no FMA), so
// a row's result does not depend on B, on the row's position or on the
// vector width (a batch gives bit for bit the decisions of one UAV at a
// time, with either kernel). The gates use std::exp and std::tanh, as
// before. forward allocates nothing once its scratch has grown to the batch
// size. The model is a plain value: copies and moves
// own their parameters (offsets, no pointers into another object).
//
// File (actor.pt): a Bundle of kind "actor" with sections "meta" (JSON:
// format, obs_dim, n_agents, hidden, action_dim, airframe, obs layout size,
// normalizer, training info, and "predictor" when it carries one) and
// "weights" (float32 parameters); an actor trained with the prediction
// network also has "predictor" (its float32 parameters, rl/predict).
//
// With a predictor whose embedding feeds the actor, the actor's input is the
// world's observation followed by the UAV's own node embedding (L floats)
// from its window of graph frames (rl/predict): obs_dim = world obs + L.
// ActorPolicy keeps each UAV's graph history and computes that embedding
// itself (Eigen), so the harness and the onboard module use such a file
// unchanged.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "rl/bundle.hpp"
#include "rl/normalizer.hpp"
#include "rl/predict/graph.hpp"
#include "rl/predict/predictor_model.hpp"
#include "sim/policy.hpp"

namespace coadm::rl {

// The prediction network an actor was trained with (and, when embedding is
// set, reads its input from).
struct ActorPredictor {
  predict::PredictorModel model;
  predict::GraphScale scale;
  bool embedding = true;  // the actor's input ends with the self node's embedding
  int embedding_dim() const { return embedding ? model.shape().lstm_hidden : 0; }
};

struct ActorShape {
  int obs_dim = 0;
  int n_agents = 0;
  int hidden = 128;
  int action_dim = sim::kActionDim;
  // 0: the Gaussian head (mean and log_std, COADM; MATD3 and MADDPG read its
  // mean as their deterministic action). > 0: a Q-value head of that many
  // outputs over the discrete table of rl/discrete_actions.hpp (QMIX, MA2D3QN).
  int q_actions = 0;
  int out_dim() const { return q_actions > 0 ? q_actions : 2 * action_dim; }
  size_t parameter_count() const;
  bool operator==(const ActorShape&) const = default;
};

class ActorModel {
 public:
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  ActorModel() = default;
  explicit ActorModel(const ActorShape& shape);
  // Value semantics: a copy or move owns its parameters and scratch.
  ActorModel(const ActorModel&) = default;
  ActorModel(ActorModel&&) noexcept = default;
  ActorModel& operator=(const ActorModel&) = default;
  ActorModel& operator=(ActorModel&&) noexcept = default;
  ~ActorModel() = default;

  const ActorShape& shape() const { return shape_; }
  void set_parameters(std::span<const float> flat);  // parameter_count() floats
  const std::vector<float>& parameters() const { return params_; }
  RunningNormalizer& normalizer() { return normalizer_; }
  const RunningNormalizer& normalizer() const { return normalizer_; }

  // obs: B x obs_dim raw observations; agents: B ids; hidden: B x H, updated
  // in place; mean and log_std: B x action_dim outputs.
  void forward(std::span<const float> obs, std::span<const int> agents, std::span<float> hidden,
               std::span<float> mean, std::span<float> log_std) const;
  // The vector kernel of the linear layers: "avx2" where the CPU has it, else
  // "portable" (SSE on x86-64). Every kernel gives bitwise equal results;
  // use_kernel switches all models (tests and benchmarks; not while another
  // thread runs forward) and returns false for a kernel this CPU lacks.
  static const char* kernel();
  static bool use_kernel(const std::string& name);
  static std::vector<std::string> kernels();  // those this CPU runs

  // Q-value head: q is B x q_actions (hidden updated in place).
  void q_values(std::span<const float> obs, std::span<const int> agents, std::span<float> hidden,
                std::span<float> q) const;

  // forward + action. Gaussian head: deterministic tanh(mean), or sampled
  // with rng. Q head: the greedy row of the discrete table, or with rng a
  // uniformly drawn row with probability epsilon (epsilon-greedy).
  void act(std::span<const float> obs, std::span<const int> agents, std::span<float> hidden,
           std::span<float> action, Rng* rng, double epsilon = 0.0) const;

  // Meta fields kept with the file.
  std::string algo = "coadm";  // the algorithm that trained it (coadm train --algo)
  // The planner whose actions it learned from (demonstrations, labels,
  // behaviour cloning): "none" for none, a planner name (pico, ...), or ""
  // when the file does not say (written before the field existed).
  std::string expert = "none";
  std::string airframe;        // "multirotor" | "fixedwing"
  uint64_t version = 0;        // policy version (learner updates)
  nlohmann::json info;         // training facts (run, steps, ...)
  std::optional<ActorPredictor> predictor;
  // The method it is evaluated and reported as: algo when trained with no
  // expert, algo + "-bc" (e.g. coadm-bc, "COADM distilled from PICO") with one.
  std::string method() const;
  // Floats of the world's observation the actor reads (obs_dim less the embedding).
  int world_obs_dim() const {
    return shape_.obs_dim - (predictor ? predictor->embedding_dim() : 0);
  }

  Bundle to_bundle() const;
  static ActorModel from_bundle(const Bundle& b, const std::string& origin);
  void save(const std::filesystem::path& path) const { to_bundle().write(path); }
  static ActorModel load(const std::filesystem::path& path);

 private:
  // Where each tensor starts: biases in params_, transposed weights in
  // packed_ (offsets, so copies and moves stay valid).
  struct Layout {
    size_t b_in = 0, b_ih = 0, b_hh = 0, b_out = 0, params = 0;     // params_
    size_t wt_in = 0, wt_ih = 0, wt_hh = 0, wt_out = 0, packed = 0;  // packed_
  };
  static Layout layout_of(const ActorShape& s);
  void pack();  // packed_ from params_ (after every change of params_)
  // Normalization, encoder and GRU (hidden updated), then the output layer into y_.
  void trunk(std::span<const float> obs, std::span<const int> agents, std::span<float> hidden) const;

  ActorShape shape_;
  Layout layout_;
  std::vector<float> params_;
  std::vector<float> packed_;  // W_in^T, W_ih^T, W_hh^T, W_out^T, row-major
  RunningNormalizer normalizer_;
  // Scratch (mutable: forward is logically const, not thread-safe per model).
  mutable std::vector<float> z_, x_, gi_, gh_, y_, log_std_;
};

// The actor as a decentralized sim::Policy (one UAV per act(), its GRU state
// as the recurrent state). Deterministic unless a sampling seed is given.
class ActorPolicy : public sim::Policy {
 public:
  explicit ActorPolicy(ActorModel model, bool stochastic = false, uint64_t seed = 1);
  std::string name() const override { return model_.method(); }
  void configure(const sim::PolicySpec& spec) override;
  int recurrent_size() const override { return model_.shape().hidden; }
  void reset(int uav, std::span<float> recurrent) override;
  void act(const sim::Observation& obs, std::span<float> recurrent,
           std::span<float> action) override;

 private:
  ActorModel model_;
  bool stochastic_;
  Rng rng_;
  // With an embedding predictor: each UAV's graph history, one window batch.
  std::vector<predict::GraphHistory> histories_;
  std::optional<predict::WindowBatch> batch_;
  std::vector<float> input_;
};

// Loads an actor file for the given airframe and method; throws UserError
// when the file is unreadable, was trained for another airframe or by another
// algorithm, or when the method and the file disagree on the expert: "coadm"
// takes only an actor trained with no planner anywhere in its training,
// "coadm-bc" only one trained with a planner's actions (the file records which).
std::unique_ptr<sim::Policy> load_actor_policy(const std::string& path, sim::AirframeType airframe,
                                               const std::string& method = "coadm");

}  // namespace coadm::rl
