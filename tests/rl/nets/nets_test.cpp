#include "rl/nets/nets.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace coadm::rl {

TEST(Nets, GradientsReachEveryParameter) {
  torch::manual_seed(1);
  const int64_t obs = 10, n = 7;
  Actor actor(obs, n, 16);
  UtilityCritic q(obs, n, 4, 32);
  Mixer mixer(n, 12, 8);
  // Two decisions of 7 agents: the second step feeds the GRU a non-zero
  // hidden state, so the recurrent weights get gradients too.
  const torch::Tensor id = torch::arange(n, torch::kLong);
  ActorOutput out = actor->forward(torch::randn({n, obs}), id, actor->initial_hidden(n));
  const torch::Tensor o = torch::randn({n, obs});
  out = actor->forward(o, id, out.hidden);
  const ActorSample s = sample_tanh_gaussian(out.mean, out.log_std);
  const torch::Tensor qs = q->forward(o, id, s.action);  // (7, 1): one utility per agent
  const torch::Tensor qtot = mixer->forward(qs.view({1, n}), torch::randn({1, 12}));
  (qtot.sum() + s.log_prob.sum() + out.hidden.sum()).backward();
  for (auto* m : std::initializer_list<torch::nn::Module*>{actor.get(), q.get(), mixer.get()}) {
    for (const auto& p : m->named_parameters()) {
      ASSERT_TRUE(p.value().grad().defined()) << p.key();
      EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
    }
  }
}

TEST(Nets, MixerIsMonotoneInEveryUtility) {
  torch::manual_seed(2);
  const int64_t n = 7, sd = 20;
  Mixer mixer(n, sd, 16);
  const torch::Tensor q = torch::randn({64, n}, torch::requires_grad());
  const torch::Tensor s = torch::randn({64, sd});
  mixer->forward(q, s).sum().backward();
  EXPECT_GE(q.grad().min().item<double>(), 0.0);  // dQ_tot/dq_n >= 0 everywhere
  EXPECT_GT(q.grad().max().item<double>(), 0.0);
  // And by finite steps: raising any q_n never lowers Q_tot.
  torch::NoGradGuard g;
  const torch::Tensor base = mixer->forward(q, s);
  for (int64_t k = 0; k < n; ++k) {
    torch::Tensor q2 = q.clone();
    q2.select(1, k).add_(0.5);
    EXPECT_GE((mixer->forward(q2, s) - base).min().item<double>(), -1e-6) << k;
  }
}

TEST(Nets, TanhGaussianLogProbMatchesNumericalDensity) {
  // 1-D: p_a(a) = N(atanh(a); mu, sigma) / (1 - a^2); check against the
  // closed form in double and against a finite-difference CDF.
  const double mu = 0.3, log_std = -0.4, sigma = std::exp(log_std);
  for (double u : {-2.0, -0.7, 0.0, 0.5, 1.8}) {
    const auto t = [](double x) { return torch::tensor({{x}}, torch::kDouble); };
    const double lp = tanh_gaussian_log_prob(t(u), t(mu), t(log_std)).item<double>();
    const double a = std::tanh(u);
    const double pdf_u = std::exp(-0.5 * std::pow((u - mu) / sigma, 2)) / (sigma * std::sqrt(2 * M_PI));
    EXPECT_NEAR(lp, std::log(pdf_u / (1 - a * a)), 1e-9) << u;
    // Numerical: P(a < A < a + h) / h via the Gaussian CDF of atanh.
    const double h = 1e-6;
    const auto cdf = [&](double x) { return 0.5 * std::erfc(-(std::atanh(x) - mu) / (sigma * std::sqrt(2.0))); };
    EXPECT_NEAR(std::exp(lp), (cdf(a + h) - cdf(a - h)) / (2 * h), 1e-4 * std::exp(lp) + 1e-7) << u;
  }
}

TEST(Nets, SoftUpdateFollowsTheFormula) {
  torch::manual_seed(3);
  Mixer a(3, 4, 5), b(3, 4, 5);
  std::vector<torch::Tensor> before;
  for (const auto& p : a->parameters()) before.push_back(p.detach().clone());
  soft_update(*a, *b, 0.001);
  const auto pa = a->parameters(), pb = b->parameters();
  for (size_t i = 0; i < pa.size(); ++i) {
    const torch::Tensor expected = 0.999 * before[i] + 0.001 * pb[i].detach();
    EXPECT_LT((pa[i].detach() - expected).abs().max().item<double>(), 1e-7);
  }
}

TEST(Nets, DeterministicActionIsTanhOfMeanAndInRange) {
  torch::manual_seed(4);
  Actor actor(6, 3, 8);
  const ActorOutput out = actor->forward(torch::randn({4, 6}) * 10, torch::tensor({0, 1, 2, 0}), actor->initial_hidden(4));
  const ActorSample d = sample_tanh_gaussian(out.mean, out.log_std, true);
  EXPECT_LT((d.action - torch::tanh(out.mean)).abs().max().item<double>(), 1e-7);
  const ActorSample s = sample_tanh_gaussian(out.mean, out.log_std);
  EXPECT_LE(s.action.abs().max().item<double>(), 1.0);
  EXPECT_GE(out.log_std.min().item<double>(), -5.0);
  EXPECT_LE(out.log_std.max().item<double>(), 2.0);
}

}  // namespace coadm::rl
