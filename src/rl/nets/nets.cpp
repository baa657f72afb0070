#include "rl/nets/nets.hpp"

#include <cmath>

#include "core/error.hpp"

namespace coadm::rl {

namespace F = torch::nn::functional;

ActorImpl::ActorImpl(int64_t obs_dim, int64_t n_agents, int64_t hidden, int64_t action_dim)
    : obs_dim_(obs_dim), n_agents_(n_agents), hidden_(hidden), action_dim_(action_dim) {
  in_ = register_module("encoder", torch::nn::Linear(obs_dim + n_agents, hidden));
  gru_ = register_module("gru", torch::nn::GRUCell(hidden, hidden));
  out_ = register_module("out", torch::nn::Linear(hidden, 2 * action_dim));
}

torch::Tensor ActorImpl::initial_hidden(int64_t batch) const {
  return torch::zeros({batch, hidden_}, in_->weight.options());
}

ActorOutput ActorImpl::forward(const torch::Tensor& obs, const torch::Tensor& agent,
                               const torch::Tensor& hidden) {
  const torch::Tensor id = F::one_hot(agent, n_agents_).to(obs.dtype());
  const torch::Tensor x = torch::relu(in_->forward(torch::cat({obs, id}, 1)));
  const torch::Tensor h = gru_->forward(x, hidden);
  const torch::Tensor y = out_->forward(h);
  ActorOutput o;
  o.mean = y.slice(1, 0, action_dim_);
  o.log_std = torch::clamp(y.slice(1, action_dim_, 2 * action_dim_), -5.0, 2.0);
  o.hidden = h;
  return o;
}

torch::Tensor tanh_gaussian_log_prob(const torch::Tensor& u, const torch::Tensor& mean,
                                     const torch::Tensor& log_std) {
  const torch::Tensor z = (u - mean) * torch::exp(-log_std);
  const torch::Tensor log_n = -0.5 * z * z - log_std - 0.5 * std::log(2.0 * M_PI);
  const torch::Tensor log_det = 2.0 * (std::log(2.0) - u - F::softplus(-2.0 * u));
  return (log_n - log_det).sum(1, true);
}

ActorSample sample_tanh_gaussian(const torch::Tensor& mean, const torch::Tensor& log_std,
                                 bool deterministic) {
  const torch::Tensor u =
      deterministic ? mean : mean + torch::exp(log_std) * torch::randn_like(mean);
  return {torch::tanh(u), tanh_gaussian_log_prob(u, mean, log_std)};
}

UtilityCriticImpl::UtilityCriticImpl(int64_t obs_dim, int64_t n_agents, int64_t action_dim,
                                     int64_t width)
    : n_agents_(n_agents) {
  net_ = register_module(
      "net", torch::nn::Sequential(torch::nn::Linear(obs_dim + n_agents + action_dim, width),
                                   torch::nn::ReLU(), torch::nn::Linear(width, width),
                                   torch::nn::ReLU(), torch::nn::Linear(width, 1)));
}

torch::Tensor UtilityCriticImpl::forward(const torch::Tensor& obs, const torch::Tensor& agent,
                                         const torch::Tensor& action) {
  const torch::Tensor id = F::one_hot(agent, n_agents_).to(obs.dtype());
  return net_->forward(torch::cat({obs, id, action}, 1));
}

MixerImpl::MixerImpl(int64_t n_agents, int64_t state_dim, int64_t embed) : n_(n_agents), embed_(embed) {
  w1_ = register_module("hyper_w1", torch::nn::Linear(state_dim, n_agents * embed));
  b1_ = register_module("hyper_b1", torch::nn::Linear(state_dim, embed));
  w2_ = register_module("hyper_w2", torch::nn::Linear(state_dim, embed));
  v_ = register_module("hyper_v", torch::nn::Sequential(torch::nn::Linear(state_dim, embed),
                                                        torch::nn::ReLU(), torch::nn::Linear(embed, 1)));
}

torch::Tensor MixerImpl::forward(const torch::Tensor& q, const torch::Tensor& state) {
  const int64_t b = q.size(0);
  const torch::Tensor w1 = torch::abs(w1_->forward(state)).view({b, n_, embed_});
  const torch::Tensor b1 = b1_->forward(state).view({b, 1, embed_});
  const torch::Tensor hidden = F::elu(torch::bmm(q.view({b, 1, n_}), w1) + b1);  // (B, 1, E)
  const torch::Tensor w2 = torch::abs(w2_->forward(state)).view({b, embed_, 1});
  return torch::bmm(hidden, w2).view({b, 1}) + v_->forward(state);
}

void export_actor_weights(ActorImpl& actor, ActorModel& model) {
  torch::NoGradGuard g;
  const auto named = actor.named_parameters();
  std::vector<float> flat;
  flat.reserve(model.shape().parameter_count());
  for (const char* name : {"encoder.weight", "encoder.bias", "gru.weight_ih", "gru.weight_hh", "gru.bias_ih",
                           "gru.bias_hh", "out.weight", "out.bias"}) {
    const torch::Tensor t = named[name].detach().to(torch::kCPU).to(torch::kFloat32).contiguous();
    flat.insert(flat.end(), t.data_ptr<float>(), t.data_ptr<float>() + t.numel());
  }
  model.set_parameters(flat);
}

RecurrentQImpl::RecurrentQImpl(int64_t obs_dim, int64_t n_agents, int64_t hidden, int64_t actions,
                               bool dueling)
    : n_agents_(n_agents), actions_(actions), dueling_(dueling) {
  in_ = register_module("encoder", torch::nn::Linear(obs_dim + n_agents, hidden));
  gru_ = register_module("gru", torch::nn::GRUCell(hidden, hidden));
  if (dueling) {
    value_ = register_module("value", torch::nn::Linear(hidden, 1));
    advantage_ = register_module("advantage", torch::nn::Linear(hidden, actions));
  } else {
    out_ = register_module("out", torch::nn::Linear(hidden, actions));
  }
}

std::pair<torch::Tensor, torch::Tensor> RecurrentQImpl::streams(const torch::Tensor& h) {
  return {value_->forward(h), advantage_->forward(h)};
}

QOutput RecurrentQImpl::forward(const torch::Tensor& obs, const torch::Tensor& agent,
                                const torch::Tensor& hidden) {
  const torch::Tensor id = F::one_hot(agent, n_agents_).to(obs.dtype());
  const torch::Tensor x = torch::relu(in_->forward(torch::cat({obs, id}, 1)));
  const torch::Tensor h = gru_->forward(x, hidden);
  if (!dueling_) return {out_->forward(h), h};
  const auto [v, a] = streams(h);
  return {v + a - a.mean(1, true), h};
}

GroupedMlpImpl::GroupedMlpImpl(int64_t groups, int64_t in, int64_t width, int64_t out) {
  auto param = [&](const char* name, std::vector<int64_t> shape, int64_t fan_in) {
    const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in));
    return register_parameter(name, torch::empty(shape).uniform_(-bound, bound));
  };
  w1_ = param("w1", {groups, in, width}, in);
  b1_ = param("b1", {groups, 1, width}, in);
  w2_ = param("w2", {groups, width, width}, width);
  b2_ = param("b2", {groups, 1, width}, width);
  w3_ = param("w3", {groups, width, out}, width);
  b3_ = param("b3", {groups, 1, out}, width);
}

torch::Tensor GroupedMlpImpl::forward(const torch::Tensor& x) {
  const torch::Tensor h1 = torch::relu(torch::baddbmm(b1_, x, w1_));
  const torch::Tensor h2 = torch::relu(torch::baddbmm(b2_, h1, w2_));
  return torch::baddbmm(b3_, h2, w3_);
}

void export_q_weights(RecurrentQImpl& q, ActorModel& model) {
  torch::NoGradGuard g;
  COADM_CHECK(model.shape().q_actions == q.actions(), "export_q_weights: head size");
  const auto named = q.named_parameters();
  std::vector<float> flat;
  flat.reserve(model.shape().parameter_count());
  auto append = [&](const torch::Tensor& t) {
    const torch::Tensor c = t.detach().to(torch::kCPU).to(torch::kFloat32).contiguous();
    flat.insert(flat.end(), c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  };
  for (const char* name : {"encoder.weight", "encoder.bias", "gru.weight_ih", "gru.weight_hh", "gru.bias_ih",
                           "gru.bias_hh"}) {
    append(named[name]);
  }
  if (q.dueling()) {
    const torch::Tensor wa = named["advantage.weight"], ba = named["advantage.bias"];
    append(named["value.weight"] + wa - wa.mean(0, true));
    append(named["value.bias"] + ba - ba.mean());
  } else {
    append(named["out.weight"]);
    append(named["out.bias"]);
  }
  model.set_parameters(flat);
}

void soft_update(torch::nn::Module& target, const torch::nn::Module& source, double tau) {
  torch::NoGradGuard guard;
  auto t = target.parameters();
  const auto s = source.parameters();
  for (size_t i = 0; i < t.size(); ++i) t[i].mul_(1.0 - tau).add_(s[i], tau);
}

}  // namespace coadm::rl
