// The deployed COADM actor, torch-free: the shared GRU tanh-Gaussian actor of
// rl/nets evaluated with Eigen, plus the observation normalizer it was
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
// File (actor.pt): a Bundle of kind "actor" with sections "meta" (JSON:
// format, obs_dim, n_agents, hidden, action_dim, airframe, obs layout size,
// normalizer, training info) and "weights" (float32 parameters).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "rl/bundle.hpp"
#include "rl/normalizer.hpp"
#include "sim/policy.hpp"

namespace coadm::rl {

struct ActorShape {
  int obs_dim = 0;
  int n_agents = 0;
  int hidden = 128;
  int action_dim = sim::kActionDim;
  size_t parameter_count() const;
  bool operator==(const ActorShape&) const = default;
};

class ActorModel {
 public:
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  ActorModel() = default;
  explicit ActorModel(const ActorShape& shape);

  const ActorShape& shape() const { return shape_; }
  void set_parameters(std::span<const float> flat);  // parameter_count() floats
  const std::vector<float>& parameters() const { return params_; }
  RunningNormalizer& normalizer() { return normalizer_; }
  const RunningNormalizer& normalizer() const { return normalizer_; }

  // obs: B x obs_dim raw observations; agents: B ids; hidden: B x H, updated
  // in place; mean and log_std: B x action_dim outputs.
  void forward(std::span<const float> obs, std::span<const int> agents, std::span<float> hidden,
               std::span<float> mean, std::span<float> log_std) const;
  // forward + action: deterministic tanh(mean), or sampled with rng.
  void act(std::span<const float> obs, std::span<const int> agents, std::span<float> hidden,
           std::span<float> action, Rng* rng) const;

  // Meta fields kept with the file.
  std::string airframe;        // "multirotor" | "fixedwing"
  uint64_t version = 0;        // policy version (learner updates)
  nlohmann::json info;         // training facts (run, steps, ...)

  Bundle to_bundle() const;
  static ActorModel from_bundle(const Bundle& b, const std::string& origin);
  void save(const std::filesystem::path& path) const { to_bundle().write(path); }
  static ActorModel load(const std::filesystem::path& path);

 private:
  void bind_views();

  ActorShape shape_;
  std::vector<float> params_;
  RunningNormalizer normalizer_;
  // Views into params_ (set by bind_views).
  const float *w_in_ = nullptr, *b_in_ = nullptr, *w_ih_ = nullptr, *w_hh_ = nullptr,
              *b_ih_ = nullptr, *b_hh_ = nullptr, *w_out_ = nullptr, *b_out_ = nullptr;
  // Scratch (mutable: forward is logically const, not thread-safe per model).
  mutable RowMatrix z_, x_, gi_, gh_, y_;
  mutable std::vector<float> log_std_;
};

// The actor as a decentralized sim::Policy (one UAV per act(), its GRU state
// as the recurrent state). Deterministic unless a sampling seed is given.
class ActorPolicy : public sim::Policy {
 public:
  explicit ActorPolicy(ActorModel model, bool stochastic = false, uint64_t seed = 1);
  std::string name() const override { return "coadm"; }
  void configure(const sim::PolicySpec& spec) override;
  int recurrent_size() const override { return model_.shape().hidden; }
  void act(const sim::Observation& obs, std::span<float> recurrent,
           std::span<float> action) override;

 private:
  ActorModel model_;
  bool stochastic_;
  Rng rng_;
};

// Loads an actor file for the given airframe; throws UserError when the file
// is unreadable or was trained for another airframe.
std::unique_ptr<sim::Policy> load_actor_policy(const std::string& path, sim::AirframeType airframe);

}  // namespace coadm::rl
