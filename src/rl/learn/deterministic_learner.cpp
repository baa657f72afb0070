// MATD3 and MADDPG (rl/learn/baselines.hpp has their losses).
#include "rl/learn/baselines.hpp"

#include <cmath>
#include <limits>
#include <utility>

#include "core/error.hpp"
#include "rl/discrete_actions.hpp"
#include "rl/learn/baseline_math.hpp"
#include "rl/learn/torch_common.hpp"
#include "rl/nets/nets.hpp"

namespace coadm::rl {

using baseline::write_td;

namespace {

UnrollStep actor_step(Actor& a) {
  return [&a](const torch::Tensor& o, const torch::Tensor& id, const torch::Tensor& h) {
    ActorOutput out = a->forward(o, id, h);
    return std::make_pair(out.mean, out.hidden);
  };
}

}  // namespace

// ---------------------------------------------------------------- MATD3, MADDPG

struct DeterministicLearner::Impl {
  LearnerConfig cfg;
  SequenceLayout L;
  torch::Device dev;
  bool twin;  // matd3
  int delay;
  Actor actor{nullptr}, actor_t{nullptr};
  GroupedMlp c1{nullptr}, c2{nullptr}, c1t{nullptr}, c2t{nullptr};
  std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt;
  std::vector<torch::Tensor> critic_params;
  BatchStager stager;

  Impl(const LearnerConfig& c, const SequenceLayout& l)
      : cfg(c), L(l), dev(pick_device(c.device)), twin(c.algo == "matd3"),
        delay(twin ? std::max(1, c.policy_delay) : 1), stager(l, dev) {
    COADM_CHECK(c.algo == "matd3" || c.algo == "maddpg", "DeterministicLearner: algo " + c.algo);
    torch::manual_seed(c.seed);
    if (c.threads > 0) torch::set_num_threads(c.threads);
    const int64_t in = L.state_dim + L.n * L.action_dim;
    actor = Actor(L.obs_dim, L.n, L.hidden, L.action_dim);
    actor_t = Actor(L.obs_dim, L.n, L.hidden, L.action_dim);
    c1 = GroupedMlp(L.n, in, c.critic_width, 1);
    c1t = GroupedMlp(L.n, in, c.critic_width, 1);
    if (twin) {
      c2 = GroupedMlp(L.n, in, c.critic_width, 1);
      c2t = GroupedMlp(L.n, in, c.critic_width, 1);
    }
    for (const auto& [target, source] : targets()) {
      target->to(dev);
      source->to(dev);
      copy_params(*target, *source);
      set_requires_grad(*target, false);
      if (source != actor.get()) {
        for (auto& p : source->parameters()) critic_params.push_back(p);
      }
    }
    actor_opt = std::make_unique<torch::optim::Adam>(actor->parameters(), torch::optim::AdamOptions(c.actor_lr));
    critic_opt = std::make_unique<torch::optim::Adam>(critic_params, torch::optim::AdamOptions(c.critic_lr));
  }
  std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>> targets() {
    std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>> t{{actor_t.get(), actor.get()},
                                                                     {c1t.get(), c1.get()}};
    if (twin) t.emplace_back(c2t.get(), c2.get());
    return t;
  }
  ArchiveParts archive() {
    ArchiveParts p;
    p.algo = cfg.algo;
    p.device = dev;
    p.shape = torch::tensor({static_cast<int64_t>(L.obs_dim), static_cast<int64_t>(L.state_dim),
                             static_cast<int64_t>(L.n), static_cast<int64_t>(L.hidden),
                             static_cast<int64_t>(L.action_dim), static_cast<int64_t>(cfg.critic_width)},
                            torch::kInt64);
    p.shape_names = "(obs, state, agents, hidden, action, critic)";
    p.modules = {{"actor", actor.get()}, {"actor_t", actor_t.get()}, {"c1", c1.get()}, {"c1t", c1t.get()}};
    if (twin) {
      p.modules.emplace_back("c2", c2.get());
      p.modules.emplace_back("c2t", c2t.get());
    }
    p.optimizers = {{"actor_opt", actor_opt.get()}, {"critic_opt", critic_opt.get()}};
    return p;
  }
  // Q (K, S, n) of every agent's critic on the same input x (K*S, in).
  torch::Tensor critic(GroupedMlp& c, const torch::Tensor& x, int64_t K, int64_t S) const {
    return c->forward(x.unsqueeze(0).expand({L.n, x.size(0), x.size(1)})).view({L.n, K, S}).permute({1, 2, 0});
  }
};

DeterministicLearner::DeterministicLearner(const LearnerConfig& cfg, const SequenceLayout& layout)
    : impl_(std::make_unique<Impl>(cfg, layout)) {}
DeterministicLearner::~DeterministicLearner() = default;

ActorShape DeterministicLearner::actor_shape() const {
  const SequenceLayout& L = impl_->L;
  return ActorShape{L.obs_dim, L.n, L.hidden, L.action_dim};
}

void DeterministicLearner::export_actor(ActorModel& model) const {
  COADM_CHECK(model.shape() == actor_shape(), "export_actor: shape mismatch");
  export_actor_weights(*impl_->actor, model);
}

ArchiveParts DeterministicLearner::archive() const { return impl_->archive(); }

double DeterministicLearner::target_checksum() const {
  ArchiveParts p;
  p.modules = {{"actor_t", impl_->actor_t.get()}, {"c1t", impl_->c1t.get()}};
  if (impl_->twin) p.modules.emplace_back("c2t", impl_->c2t.get());
  return archive_checksum(p);
}

UpdateStats DeterministicLearner::update(std::span<const float> items, std::span<const float> weights,
                                         const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                                         std::span<float> td, const UpdateOptions& options) {
  Impl& I = *impl_;
  COADM_CHECK(td.size() == weights.size(), "Learner::update: batch sizes");
  set_learning_rate(*I.actor_opt, I.cfg.actor_lr * options.lr_scale);
  set_learning_rate(*I.critic_opt, I.cfg.critic_lr * options.lr_scale);
  const StagedBatch b = I.stager.stage(items, weights, obs_norm, state_norm);
  const int64_t S = b.S, n = b.n, K = b.K, A = b.A;
  const bool actor_turn = (updates_ + 1) % static_cast<uint64_t>(I.delay) == 0;
  const torch::Tensor alive_c = b.alive_now(), alive_n = b.alive_next(), mask = b.mask();
  const torch::Tensor agent_mask = alive_c * mask.unsqueeze(2);  // (K, S, n)
  const torch::Tensor decisions = agent_mask.sum().clamp_min(1.0);
  const torch::Tensor st_c = b.state_now(), st_n = b.state_next();
  // ---- critics ----
  torch::Tensor y;
  {
    torch::NoGradGuard g;
    const torch::Tensor mean_t = unroll(b, true, actor_step(I.actor_t)).slice(0, 1, K + 1);  // (K, S*n, A)
    torch::Tensor a_next = I.twin ? baseline::smoothed_target_action(mean_t, I.cfg.policy_noise, I.cfg.noise_clip)
                                  : torch::tanh(mean_t);
    a_next = a_next.view({K, S, n, A}) * alive_n.unsqueeze(3);
    const torch::Tensor x_next = baseline::critic_input(st_n, a_next.view({K * S, n, A}));
    torch::Tensor q_next = I.critic(I.c1t, x_next, K, S);
    if (I.twin) q_next = torch::min(q_next, I.critic(I.c2t, x_next, K, S));
    y = n_step_targets(b.agent_reward(I.cfg.reward_scale) * b.alive_now(), alive_n * q_next,
                       b.not_terminal(), b.next_ok(), I.cfg.gamma, I.cfg.n_step);
  }
  const torch::Tensor a_buf = b.act.slice(0, b.B, b.B + K).reshape({K * S, n, A});
  const torch::Tensor x_now = baseline::critic_input(st_c, a_buf);
  const torch::Tensor q1 = I.critic(I.c1, x_now, K, S);
  const torch::Tensor w = agent_mask * b.isw.view({1, S, 1});
  torch::Tensor critic_loss = (w * (q1 - y).pow(2)).sum() / decisions;
  if (I.twin) critic_loss = critic_loss + (w * (I.critic(I.c2, x_now, K, S) - y).pow(2)).sum() / decisions;
  if (inject_nan_) {
    critic_loss = critic_loss * std::numeric_limits<float>::quiet_NaN();
    inject_nan_ = false;
  }
  // ---- actor, on its turn, through the critic as it is now (frozen) ----
  torch::Tensor actor_loss;
  if (actor_turn) {
    const torch::Tensor mean = unroll(b, false, actor_step(I.actor)).slice(0, 0, K);  // (K, S*n, A)
    const torch::Tensor a_pi = torch::tanh(mean).reshape({K * S, n, A});
    const torch::Tensor a_mix = baseline::own_action_substituted(a_buf, a_pi);  // (n, K*S, n, A)
    const torch::Tensor x_mix =
        torch::cat({st_c.unsqueeze(0).expand({n, K * S, b.sd}), a_mix.reshape({n, K * S, n * A})}, 2);
    for (auto& p : I.critic_params) p.set_requires_grad(false);
    const torch::Tensor q_pi = I.c1->forward(x_mix).view({n, K, S}).permute({1, 2, 0});
    for (auto& p : I.critic_params) p.set_requires_grad(true);
    const torch::Tensor reg = (mean.view({K, S, n, A}).pow(2).mean(3) * agent_mask).sum() / decisions;
    actor_loss = -(agent_mask * q_pi).sum() / decisions + I.cfg.action_l2 * reg;
    if (inject_nan_actor_) {
      actor_loss = actor_loss * std::numeric_limits<float>::quiet_NaN();
      inject_nan_actor_ = false;
    }
  }
  UpdateStats st;
  st.critic_loss = critic_loss.item<double>();
  st.actor_loss = actor_turn ? actor_loss.item<double>() : 0.0;
  if (!std::isfinite(st.critic_loss) || !std::isfinite(st.actor_loss)) {
    st.skipped = true;
    ++skipped_;
    return st;
  }
  if (actor_turn) {
    I.actor_opt->zero_grad();
    actor_loss.backward();
    torch::nn::utils::clip_grad_norm_(I.actor->parameters(), I.cfg.grad_clip);
    I.actor_opt->step();
  }
  I.critic_opt->zero_grad();
  critic_loss.backward();
  torch::nn::utils::clip_grad_norm_(I.critic_params, I.cfg.grad_clip);
  I.critic_opt->step();
  if (actor_turn) {
    for (const auto& [target, source] : I.targets()) soft_update(*target, *source, I.cfg.tau);
  }
  const torch::Tensor abs_delta = (q1.detach() - y).abs();
  write_td(abs_delta, agent_mask, td, {0, 2});
  st.td_mean = ((abs_delta * agent_mask).sum() / decisions).item<double>();
  st.q_mean = ((q1.detach() * agent_mask).sum() / decisions).item<double>();
  ++updates_;
  return st;
}

}  // namespace coadm::rl
