// QMIX and MA2D3QN (rl/learn/baselines.hpp has their losses).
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

UnrollStep q_step(RecurrentQ& q) {
  return [&q](const torch::Tensor& o, const torch::Tensor& id, const torch::Tensor& h) {
    QOutput out = q->forward(o, id, h);
    return std::make_pair(out.q, out.hidden);
  };
}

}  // namespace

// ---------------------------------------------------------------- QMIX, MA2D3QN

struct ValueLearner::Impl {
  LearnerConfig cfg;
  SequenceLayout L;
  torch::Device dev;
  bool mixer;  // qmix
  RecurrentQ q{nullptr}, qt{nullptr};
  Mixer m{nullptr}, mt{nullptr};
  std::unique_ptr<torch::optim::Adam> opt;
  std::vector<torch::Tensor> params;
  BatchStager stager;

  Impl(const LearnerConfig& c, const SequenceLayout& l)
      : cfg(c), L(l), dev(pick_device(c.device)), mixer(c.algo == "qmix"), stager(l, dev) {
    COADM_CHECK(c.algo == "qmix" || c.algo == "ma2d3qn", "ValueLearner: algo " + c.algo);
    torch::manual_seed(c.seed);
    if (c.threads > 0) torch::set_num_threads(c.threads);
    const bool dueling = !mixer;
    q = RecurrentQ(L.obs_dim, L.n, L.hidden, kDiscreteActions, dueling);
    qt = RecurrentQ(L.obs_dim, L.n, L.hidden, kDiscreteActions, dueling);
    if (mixer) {
      m = Mixer(L.n, L.state_dim, c.qmix_hidden);
      mt = Mixer(L.n, L.state_dim, c.qmix_hidden);
    }
    for (const auto& [target, source] : targets()) {
      target->to(dev);
      source->to(dev);
      copy_params(*target, *source);
      set_requires_grad(*target, false);
      for (auto& p : source->parameters()) params.push_back(p);
    }
    opt = std::make_unique<torch::optim::Adam>(params, torch::optim::AdamOptions(c.critic_lr));
  }
  std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>> targets() {
    std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>> t{{qt.get(), q.get()}};
    if (mixer) t.emplace_back(mt.get(), m.get());
    return t;
  }
  ArchiveParts archive() {
    ArchiveParts p;
    p.algo = cfg.algo;
    p.device = dev;
    p.shape = torch::tensor({static_cast<int64_t>(L.obs_dim), static_cast<int64_t>(L.state_dim),
                             static_cast<int64_t>(L.n), static_cast<int64_t>(L.hidden),
                             static_cast<int64_t>(kDiscreteActions),
                             static_cast<int64_t>(mixer ? cfg.qmix_hidden : 0)},
                            torch::kInt64);
    p.shape_names = "(obs, state, agents, hidden, actions, mixer)";
    p.modules = {{"q", q.get()}, {"qt", qt.get()}};
    if (mixer) {
      p.modules.emplace_back("mixer", m.get());
      p.modules.emplace_back("mixer_t", mt.get());
    }
    p.optimizers = {{"opt", opt.get()}};
    return p;
  }
};

ValueLearner::ValueLearner(const LearnerConfig& cfg, const SequenceLayout& layout)
    : impl_(std::make_unique<Impl>(cfg, layout)) {}
ValueLearner::~ValueLearner() = default;

ActorShape ValueLearner::actor_shape() const {
  const SequenceLayout& L = impl_->L;
  return ActorShape{L.obs_dim, L.n, L.hidden, L.action_dim, kDiscreteActions};
}

void ValueLearner::export_actor(ActorModel& model) const {
  COADM_CHECK(model.shape() == actor_shape(), "export_actor: shape mismatch");
  export_q_weights(*impl_->q, model);
}

ArchiveParts ValueLearner::archive() const { return impl_->archive(); }

UpdateStats ValueLearner::update(std::span<const float> items, std::span<const float> weights,
                                 const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                                 std::span<float> td, const UpdateOptions& options) {
  Impl& I = *impl_;
  COADM_CHECK(td.size() == weights.size(), "Learner::update: batch sizes");
  set_learning_rate(*I.opt, I.cfg.critic_lr * options.lr_scale);
  const StagedBatch b = I.stager.stage(items, weights, obs_norm, state_norm, true);
  const int64_t S = b.S, n = b.n, K = b.K;
  const torch::Tensor q_all = unroll(b, false, q_step(I.q));   // (K+1, S*n, Ka)
  const torch::Tensor qt_all = unroll(b, true, q_step(I.qt));
  const torch::Tensor alive_c = b.alive_now(), alive_n = b.alive_next(), mask = b.mask();
  const torch::Tensor idx = b.action_index.slice(0, b.B, b.B + K).unsqueeze(2);
  const torch::Tensor q_taken = q_all.slice(0, 0, K).gather(2, idx).squeeze(2).view({K, S, n}) * alive_c;
  torch::Tensor q_next;
  {
    torch::NoGradGuard g;
    q_next = baseline::double_q_value(q_all.slice(0, 1, K + 1), qt_all.slice(0, 1, K + 1)).view({K, S, n}) *
             alive_n;
  }
  const torch::Tensor agent_mask = alive_c * mask.unsqueeze(2);
  const torch::Tensor decisions = agent_mask.sum().clamp_min(1.0);
  torch::Tensor loss, abs_delta, td_weight;
  std::vector<int64_t> td_dims;
  if (I.mixer) {
    const torch::Tensor q_tot = I.m->forward(q_taken.view({K * S, n}), b.state_now()).view({K, S});
    torch::Tensor y;
    {
      torch::NoGradGuard g;
      const torch::Tensor next_tot = I.mt->forward(q_next.view({K * S, n}), b.state_next()).view({K, S});
      const torch::Tensor r_tot = b.total_reward(I.cfg.reward_scale, I.cfg.team_sum);
      y = n_step_targets(r_tot, next_tot, b.not_terminal(), b.next_ok(), I.cfg.gamma, I.cfg.n_step);
    }
    loss = (mask * b.isw * (q_tot - y).pow(2)).sum() / mask.sum().clamp_min(1.0);
    abs_delta = (q_tot.detach() - y).abs();
    td_weight = mask;
    td_dims = {0};
  } else {
    torch::Tensor y;
    {
      torch::NoGradGuard g;
      y = n_step_targets(b.agent_reward(I.cfg.reward_scale) * b.alive_now(), q_next, b.not_terminal(),
                         b.next_ok(), I.cfg.gamma, I.cfg.n_step);
    }
    loss = (agent_mask * b.isw.view({1, S, 1}) * (q_taken - y).pow(2)).sum() / decisions;
    abs_delta = (q_taken.detach() - y).abs();
    td_weight = agent_mask;
    td_dims = {0, 2};
  }
  if (inject_nan_) {
    loss = loss * std::numeric_limits<float>::quiet_NaN();
    inject_nan_ = false;
  }
  UpdateStats st;
  st.critic_loss = loss.item<double>();
  if (!std::isfinite(st.critic_loss)) {
    st.skipped = true;
    ++skipped_;
    return st;
  }
  I.opt->zero_grad();
  loss.backward();
  torch::nn::utils::clip_grad_norm_(I.params, I.cfg.grad_clip);
  I.opt->step();
  for (const auto& [target, source] : I.targets()) soft_update(*target, *source, I.cfg.tau);
  write_td(abs_delta, td_weight, td, td_dims);
  st.td_mean = ((abs_delta * td_weight).sum() / td_weight.sum().clamp_min(1.0)).item<double>();
  st.q_mean = ((q_taken.detach() * agent_mask).sum() / decisions).item<double>();
  ++updates_;
  return st;
}

}  // namespace coadm::rl
