#include "rl/learn/learner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.hpp"
#include "rl/credit/credit.hpp"
#include "rl/learn/baselines.hpp"
#include "rl/learn/torch_common.hpp"
#include "rl/nets/nets.hpp"

namespace coadm::rl {


struct CoadmLearner::Impl {
  LearnerConfig cfg;
  SequenceLayout L;
  torch::Device dev;
  Actor actor{nullptr};
  UtilityCritic q1{nullptr}, q2{nullptr}, q1t{nullptr}, q2t{nullptr};
  Mixer m1{nullptr}, m2{nullptr}, m1t{nullptr}, m2t{nullptr};
  // Copies of the online critics the actor's loss goes through (refreshed
  // every update; never trained, never saved).
  UtilityCritic q1f{nullptr}, q2f{nullptr};
  Mixer m1f{nullptr}, m2f{nullptr};
  torch::Tensor log_alpha;
  std::unique_ptr<torch::optim::Adam> actor_opt, critic_opt, alpha_opt;
  std::vector<torch::Tensor> critic_params;
  // Host staging buffers (reused between updates).
  std::unique_ptr<CreditAllocator> credit;
  std::vector<float> credit_c, credit_R, credit_tot, credit_alive, credit_r;
  BatchStager stager;

  Impl(const LearnerConfig& c, const SequenceLayout& l)
      : cfg(c), L(l), dev(pick_device(c.device)), stager(l, dev) {
    torch::manual_seed(c.seed);
    if (c.threads > 0) torch::set_num_threads(c.threads);
    const int64_t od = L.obs_dim, n = L.n, sd = L.state_dim;
    actor = Actor(od, n, L.hidden, L.action_dim);
    q1 = UtilityCritic(od, n, L.action_dim, c.critic_width);
    q2 = UtilityCritic(od, n, L.action_dim, c.critic_width);
    q1t = UtilityCritic(od, n, L.action_dim, c.critic_width);
    q2t = UtilityCritic(od, n, L.action_dim, c.critic_width);
    m1 = Mixer(n, sd, c.qmix_hidden);
    m2 = Mixer(n, sd, c.qmix_hidden);
    m1t = Mixer(n, sd, c.qmix_hidden);
    m2t = Mixer(n, sd, c.qmix_hidden);
    q1f = UtilityCritic(od, n, L.action_dim, c.critic_width);
    q2f = UtilityCritic(od, n, L.action_dim, c.critic_width);
    m1f = Mixer(n, sd, c.qmix_hidden);
    m2f = Mixer(n, sd, c.qmix_hidden);
    for (const auto& [key, m] : modules()) m->to(dev);
    for (const auto& [copy, source] : frozen()) copy->to(dev);
    for (auto pairs : {targets(), frozen()}) {
      for (const auto& [copy, source] : pairs) {
        copy_params(*copy, *source);
        set_requires_grad(*copy, false);
      }
    }
    log_alpha = torch::full({n}, std::log(c.initial_alpha), torch::TensorOptions().device(dev)).requires_grad_(true);
    actor_opt = std::make_unique<torch::optim::Adam>(actor->parameters(), torch::optim::AdamOptions(c.actor_lr));
    for (const auto& [target, source] : targets()) {
      for (auto& p : source->parameters()) critic_params.push_back(p);
    }
    critic_opt = std::make_unique<torch::optim::Adam>(critic_params, torch::optim::AdamOptions(c.critic_lr));
    alpha_opt = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{log_alpha},
                                                     torch::optim::AdamOptions(c.alpha_lr));
    if (c.credit_weight > 0) credit = std::make_unique<CreditAllocator>(CreditOptions{c.credit_rho, 8});
  }

  // Every module and optimizer under its archive key (checkpoints), and the
  // (target, online) pairs of the soft updates.
  std::vector<std::pair<const char*, torch::nn::Module*>> modules() {
    return {{"actor", actor.get()}, {"q1", q1.get()}, {"q2", q2.get()}, {"q1t", q1t.get()}, {"q2t", q2t.get()},
            {"m1", m1.get()},       {"m2", m2.get()}, {"m1t", m1t.get()}, {"m2t", m2t.get()}};
  }
  std::vector<std::pair<const char*, torch::optim::Optimizer*>> optimizers() {
    return {{"actor_opt", actor_opt.get()}, {"critic_opt", critic_opt.get()}, {"alpha_opt", alpha_opt.get()}};
  }
  std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>> targets() {
    return {{q1t.get(), q1.get()}, {q2t.get(), q2.get()}, {m1t.get(), m1.get()}, {m2t.get(), m2.get()}};
  }
  std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>> frozen() {
    return {{q1f.get(), q1.get()}, {q2f.get(), q2.get()}, {m1f.get(), m1.get()}, {m2f.get(), m2.get()}};
  }

  ArchiveParts archive() {
    ArchiveParts p;
    p.algo = "coadm";
    p.device = dev;
    p.shape = torch::tensor({static_cast<int64_t>(L.obs_dim), static_cast<int64_t>(L.state_dim),
                             static_cast<int64_t>(L.n), static_cast<int64_t>(L.hidden),
                             static_cast<int64_t>(L.action_dim), static_cast<int64_t>(cfg.critic_width),
                             static_cast<int64_t>(cfg.qmix_hidden)},
                            torch::kInt64);
    p.shape_names = "(obs, state, agents, hidden, action, critic, mixer)";
    for (const auto& [key, m] : modules()) p.modules.emplace_back(key, m);
    for (const auto& [key, o] : optimizers()) p.optimizers.emplace_back(key, o);
    p.tensors.emplace_back("log_alpha", &log_alpha);
    return p;
  }
};

std::string Learner::save() const { return save_archive(archive(), updates_, skipped_); }

void Learner::load(const std::string& bytes, const std::string& origin) {
  load_archive(bytes, origin, archive(), updates_, skipped_);
}

std::string Learner::device() const { return archive().device.str(); }

double Learner::parameter_checksum() const { return archive_checksum(archive()); }

std::map<std::string, double> Learner::module_checksums() const {
  std::map<std::string, double> out;
  const ArchiveParts parts = archive();
  for (const auto& [key, m] : parts.modules) {
    ArchiveParts one;
    one.modules = {{key, m}};
    out[key] = archive_checksum(one);
  }
  return out;
}

std::unique_ptr<Learner> make_learner(const LearnerConfig& cfg, const SequenceLayout& layout) {
  check_algorithm(cfg.algo);
  if (cfg.algo == "coadm") return std::make_unique<CoadmLearner>(cfg, layout);
  if (is_value_based(cfg.algo)) return std::make_unique<ValueLearner>(cfg, layout);
  return std::make_unique<DeterministicLearner>(cfg, layout);
}

CoadmLearner::CoadmLearner(const LearnerConfig& cfg, const SequenceLayout& layout)
    : impl_(std::make_unique<Impl>(cfg, layout)) {}

CoadmLearner::~CoadmLearner() = default;

ActorShape CoadmLearner::actor_shape() const {
  return ActorShape{impl_->L.obs_dim, impl_->L.n, impl_->L.hidden, impl_->L.action_dim};
}

std::vector<double> CoadmLearner::alphas() const {
  torch::Tensor a = impl_->log_alpha.detach().exp().to(torch::kCPU).to(torch::kFloat64);
  return std::vector<double>(a.data_ptr<double>(), a.data_ptr<double>() + a.numel());
}

UpdateStats CoadmLearner::update(std::span<const float> items, std::span<const float> weights,
                            const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                            std::span<float> td, const UpdateOptions& options) {
  Impl& I = *impl_;
  const SequenceLayout& L = I.L;
  const int64_t S = static_cast<int64_t>(weights.size()), n = L.n, T = L.frames(), B = L.burn_in,
                K = L.length, od = L.obs_dim, sd = L.state_dim, A = L.action_dim;
  COADM_CHECK(td.size() == static_cast<size_t>(S), "Learner::update: batch sizes");
  set_learning_rate(*I.actor_opt, I.cfg.actor_lr * options.lr_scale);
  set_learning_rate(*I.critic_opt, I.cfg.critic_lr * options.lr_scale);
  set_learning_rate(*I.alpha_opt, I.cfg.alpha_lr * options.lr_scale);
  const bool bc = L.expert && options.bc_weight > 0;
  const StagedBatch sb = I.stager.stage(items, weights, obs_norm, state_norm);
  const torch::Tensor &obs = sb.obs, &state = sb.state, &act = sb.act, &alive = sb.alive,
                      &step_ok = sb.step_ok, &term = sb.term, &isw = sb.isw,
                      &ids = sb.ids;
  torch::Tensor h = sb.h0;

  // ---- actor unroll: burn-in without gradients, then K + 1 frames ----
  auto keep = [&](int64_t t) { return sb.keep(t); };  // (S*n, 1)
  {
    torch::NoGradGuard g;
    for (int64_t t = 0; t < B; ++t) {
      const ActorOutput o = I.actor->forward(obs[t], ids, h);
      const torch::Tensor k = keep(t);
      h = k * o.hidden + (1 - k) * h;
    }
  }
  std::vector<torch::Tensor> means, log_stds;
  for (int64_t t = B; t < T; ++t) {
    const ActorOutput o = I.actor->forward(obs[t], ids, h);
    const torch::Tensor k = keep(t);
    h = k * o.hidden + (1 - k) * h;
    means.push_back(o.mean);
    log_stds.push_back(o.log_std);
  }
  const torch::Tensor mean = torch::stack(means), log_std = torch::stack(log_stds);  // (K+1, S*n, A)
  const torch::Tensor u = mean + torch::exp(log_std) * torch::randn_like(mean);
  const torch::Tensor a_pi = torch::tanh(u);
  const torch::Tensor logp =
      tanh_gaussian_log_prob(u.reshape({-1, A}), mean.reshape({-1, A}), log_std.reshape({-1, A}))
          .view({K + 1, S, n});

  // L_bc over the loss frames' flying UAVs (needs expert labels).
  auto behaviour_cloning_loss = [&] {
    const torch::Tensor agent_mask = alive.slice(0, B, B + K) * step_ok.slice(0, B, B + K).unsqueeze(2);
    const torch::Tensor a_exp = sb.expert.slice(0, B, B + K).view({K, S, n, A});
    const torch::Tensor a_det = torch::tanh(mean.slice(0, 0, K)).view({K, S, n, A});
    return ((a_det - a_exp).pow(2).sum(3) * agent_mask).sum() / agent_mask.sum().clamp_min(1.0);
  };
  if (options.bc_only && L.expert) {
    // Behaviour-cloning warm start: the actor alone, no critic work.
    const torch::Tensor bc_loss = behaviour_cloning_loss();
    UpdateStats st;
    st.bc_loss = bc_loss.item<double>();
    st.actor_loss = st.bc_loss;
    if (inject_nan_actor_ || !std::isfinite(st.bc_loss)) {
      inject_nan_actor_ = false;
      st.skipped = true;
      ++skipped_;
      return st;
    }
    I.actor_opt->zero_grad();
    bc_loss.backward();  // alone, its weight would only rescale the step Adam normalizes
    torch::nn::utils::clip_grad_norm_(I.actor->parameters(), I.cfg.grad_clip);
    I.actor_opt->step();
    st.td_valid = false;
    st.alpha_mean = I.log_alpha.detach().exp().mean().item<double>();
    ++updates_;
    return st;
  }
  // The entropy terms aggregate over the UAVs as the rewards do (sum, or the
  // mean over n): with a mean team reward and summed entropies every UAV's
  // entropy would weigh n times its share of Q_tot, and the soft values would
  // be mostly entropy.
  const double ent_w = I.cfg.team_sum ? 1.0 : 1.0 / static_cast<double>(n);
  const torch::Tensor alpha = I.log_alpha.exp();  // (n)
  const torch::Tensor alive_c = alive.slice(0, B, B + K), alive_n = alive.slice(0, B + 1, T);
  const torch::Tensor mask = step_ok.slice(0, B, B + K);  // (K, S)
  const torch::Tensor count = mask.sum().clamp_min(1.0);
  const torch::Tensor obs_c = obs.slice(0, B, B + K).reshape({K * S * n, od});
  const torch::Tensor obs_n = obs.slice(0, B + 1, T).reshape({K * S * n, od});
  const torch::Tensor st_c = state.slice(0, B, B + K).reshape({K * S, sd});
  const torch::Tensor st_n = state.slice(0, B + 1, T).reshape({K * S, sd});
  const torch::Tensor ids_k = ids.repeat({K});

  auto q_agents = [&](UtilityCritic& q, const torch::Tensor& o, const torch::Tensor& a,
                      const torch::Tensor& alive_mask) {
    return q->forward(o, ids_k, a).view({K, S, n}) * alive_mask;  // (K, S, n)
  };
  auto mix = [&](Mixer& m, const torch::Tensor& qn, const torch::Tensor& st) {
    return m->forward(qn.view({K * S, n}), st).view({K, S});
  };
  auto q_tot = [&](UtilityCritic& q, Mixer& m, const torch::Tensor& o, const torch::Tensor& a,
                   const torch::Tensor& alive_mask, const torch::Tensor& st) {
    return mix(m, q_agents(q, o, a, alive_mask), st);
  };

  // The critic's loss (Eq. 12) and the actor's (Eq. 11) touch no common
  // weights: the actor's goes through frozen copies of the critics as they
  // are before this update's critic step, the critic's uses the actor's
  // sampled actions as values only. So the two branches run side by side on
  // two threads, first their forward passes (then every loss is checked
  // finite before anything is stepped), then their backward passes and steps.
  for (const auto& [frozen, live] : I.frozen()) copy_params(*frozen, *live);
  const bool local = I.credit != nullptr;
  torch::Tensor y, v_agent, R_agent, r_tot, not_term, next_ok, qt1, critic_loss, local_loss;
  double credit_spread = 0, credit_local = 0;
  auto critic_forward = [&] {
    {
      torch::NoGradGuard g;
      const torch::Tensor a_n = a_pi.slice(0, 1, K + 1).reshape({K * S * n, A});
      const torch::Tensor lp_n = logp.slice(0, 1, K + 1);
      const torch::Tensor qn1 = q_agents(I.q1t, obs_n, a_n, alive_n), qn2 = q_agents(I.q2t, obs_n, a_n, alive_n);
      const torch::Tensor ent_agent = ent_w * alpha.view({1, 1, n}) * lp_n * alive_n;  // (K, S, n)
      const torch::Tensor v = torch::min(mix(I.m1t, qn1, st_n), mix(I.m2t, qn2, st_n)) - ent_agent.sum(2);
      R_agent = sb.reward(I.cfg.reward_scale / (I.cfg.team_sum ? 1.0 : static_cast<double>(n)));
      // The team reward holds the swarm-level terms beside the UAVs' own: its
      // surplus over sum_n R_n is what the credit allocation splits.
      r_tot = sb.total_reward(I.cfg.reward_scale, I.cfg.team_sum);
      not_term = 1 - term.slice(0, B, B + K);
      next_ok = sb.next_ok();
      y = n_step_targets(r_tot, v, not_term, next_ok, I.cfg.gamma, I.cfg.n_step);
      if (local) v_agent = (torch::min(qn1, qn2) - ent_agent) * alive_n;
    }
    const torch::Tensor a_c = act.slice(0, B, B + K).reshape({K * S * n, A});
    const torch::Tensor qa1 = q_agents(I.q1, obs_c, a_c, alive_c), qa2 = q_agents(I.q2, obs_c, a_c, alive_c);
    qt1 = mix(I.m1, qa1, st_c);
    const torch::Tensor qt2 = mix(I.m2, qa2, st_c);
    critic_loss = (mask * isw * ((qt1 - y).pow(2) + (qt2 - y).pow(2))).sum() / count;
    local_loss = torch::zeros({}, critic_loss.options());
    if (local) {
      // Per-UAV rewards r_n by hybrid credit allocation on the host (batched),
      // then the local TD loss of every utility on its own r_n.
      const torch::Tensor m_agent = (alive_c * mask.unsqueeze(2)).contiguous();  // (K, S, n)
      const torch::Tensor y_part = I.cfg.gamma * not_term.unsqueeze(2) * v_agent;
      {
        torch::NoGradGuard g;
        auto host = [](const torch::Tensor& t, std::vector<float>& v) {
          const torch::Tensor h = t.to(torch::kCPU).contiguous();
          v.assign(h.data_ptr<float>(), h.data_ptr<float>() + h.numel());
        };
        host(qa1.detach() - y_part, I.credit_c);
        host(R_agent, I.credit_R);
        host(r_tot * mask, I.credit_tot);
        host(m_agent, I.credit_alive);
        I.credit_r.assign(I.credit_c.size(), std::numeric_limits<float>::quiet_NaN());
        // Non-finite values leave r_n NaN: the loss turns NaN and the batch is skipped.
        if (std::all_of(I.credit_c.begin(), I.credit_c.end(), [](float x) { return std::isfinite(x); })) {
          CreditBatch<float> in;
          in.agents = static_cast<size_t>(n);
          in.value_reward = I.credit_c;
          in.local_reward = I.credit_R;
          in.team_reward = I.credit_tot;
          in.alive = I.credit_alive;
          CreditResult<float> out;
          out.reward = I.credit_r;
          I.credit->allocate(in, out);
        }
      }
      const torch::Tensor r_n = torch::from_blob(I.credit_r.data(), {K, S, n}, torch::kFloat32).to(I.dev);
      // The LP splits one decision's reward (y_part is its one-step bootstrap);
      // the utilities then learn from the allocated rewards (0 for UAVs not
      // flying) over n steps.
      const torch::Tensor y_n = n_step_targets(r_n, v_agent, not_term, next_ok, I.cfg.gamma, I.cfg.n_step);
      const torch::Tensor agent_count = m_agent.sum().clamp_min(1.0);
      local_loss = (m_agent * isw.view({1, S, 1}) * ((qa1 - y_n).pow(2) + (qa2 - y_n).pow(2))).sum() /
                   agent_count;
      critic_loss = critic_loss + I.cfg.credit_weight * local_loss;
      credit_spread = ((r_n - R_agent).abs() * m_agent).sum().div(agent_count).item<double>();
      credit_local = (R_agent.abs() * m_agent).sum().div(agent_count).item<double>();
    }
    if (inject_nan_) {
      critic_loss = critic_loss * std::numeric_limits<float>::quiet_NaN();
      inject_nan_ = false;
    }
  };

  // ---- actor (Eq. 11) through the frozen critics ----
  const torch::Tensor lp_now = logp.slice(0, 0, K);
  const torch::Tensor agent_mask = alive_c * mask.unsqueeze(2);  // (K, S, n)
  const torch::Tensor agent_count = agent_mask.sum().clamp_min(1.0);
  torch::Tensor actor_loss, bc_loss;
  auto actor_forward = [&] {
    const torch::Tensor a_now = a_pi.slice(0, 0, K).reshape({K * S * n, A});
    const torch::Tensor qp = torch::min(q_tot(I.q1f, I.m1f, obs_c, a_now, alive_c, st_c),
                                        q_tot(I.q2f, I.m2f, obs_c, a_now, alive_c, st_c));
    const torch::Tensor ent_now = ent_w * (alpha.detach().view({1, 1, n}) * lp_now * alive_c).sum(2);
    const torch::Tensor sac_loss = (mask * (ent_now - qp)).sum() / count;
    bc_loss = L.expert ? behaviour_cloning_loss() : torch::zeros({}, sac_loss.options());
    actor_loss = sac_loss;
    if (bc) {
      const torch::Tensor q_scale = (qp.detach().abs() * mask).sum().div(count).clamp_min(1.0);
      actor_loss = options.bc_only ? options.bc_weight * bc_loss
                                   : sac_loss / q_scale + options.bc_weight * bc_loss;
    }
    if (inject_nan_actor_) {
      actor_loss = actor_loss * std::numeric_limits<float>::quiet_NaN();
      inject_nan_actor_ = false;
    }
  };
  side_by_side(actor_forward, critic_forward);
  // ---- temperature (Eq. 13) ----
  const torch::Tensor alpha_loss =
      -(I.log_alpha.view({1, 1, n}) * (lp_now.detach() + I.cfg.target_entropy) * agent_mask).sum() /
      agent_count;

  UpdateStats st;
  st.critic_loss = critic_loss.item<double>();
  st.actor_loss = actor_loss.item<double>();
  st.alpha_loss = alpha_loss.item<double>();
  st.bc_loss = bc_loss.item<double>();
  st.local_loss = local_loss.item<double>();
  st.credit_spread = credit_spread;
  st.credit_local = credit_local;
  st.team_reward = (sb.team_reward(I.cfg.reward_scale) * mask).sum().div(count).item<double>();
  if (!std::isfinite(st.critic_loss) || !std::isfinite(st.actor_loss) || !std::isfinite(st.alpha_loss)) {
    st.skipped = true;  // nothing has been stepped
    ++skipped_;
    return st;
  }
  side_by_side(
      [&] {
        I.actor_opt->zero_grad();
        actor_loss.backward();
        torch::nn::utils::clip_grad_norm_(I.actor->parameters(), I.cfg.grad_clip);
        I.actor_opt->step();
      },
      [&] {
        I.critic_opt->zero_grad();
        critic_loss.backward();
        torch::nn::utils::clip_grad_norm_(I.critic_params, I.cfg.grad_clip);
        I.critic_opt->step();
      });
  I.alpha_opt->zero_grad();
  alpha_loss.backward();
  I.alpha_opt->step();

  // ---- targets, priorities, stats ----
  for (const auto& [target, source] : I.targets()) soft_update(*target, *source, I.cfg.tau);
  {
    torch::NoGradGuard g;
    const torch::Tensor per = ((qt1.detach() - y).abs() * mask).sum(0) / mask.sum(0).clamp_min(1.0);
    const torch::Tensor per_cpu = per.to(torch::kCPU).contiguous();
    std::copy_n(per_cpu.data_ptr<float>(), S, td.data());
    st.td_mean = per.mean().item<double>();
    st.q_mean = ((qt1.detach() * mask).sum() / count).item<double>();
    st.entropy = (-(lp_now.detach() * agent_mask).sum() / agent_count).item<double>();
    st.alpha_mean = alpha.detach().mean().item<double>();
  }
  ++updates_;
  return st;
}

ArchiveParts CoadmLearner::archive() const { return impl_->archive(); }

void CoadmLearner::export_actor(ActorModel& model) const {
  COADM_CHECK(model.shape() == actor_shape(), "export_actor: shape mismatch");
  export_actor_weights(*impl_->actor, model);
}


}  // namespace coadm::rl
