// The learned baselines beside COADM (issue 10), one benchmark per algorithm:
//   BM_AlgoUpdate/algo: one learner update at the configs' default batch (256
//     transitions: 32 sequences of 8 decisions + 4 burn-in) for 7 agents with
//     the full-size observation and state, one torch thread; updates/s.
//     algo: 0 coadm, 1 qmix, 2 ma2d3qn, 3 matd3, 4 maddpg (label).
//     matd3 alternates critic-only and critic+actor updates (policy_delay 2):
//     its time is the mean of the two.
//   BM_AlgoDecision/algo: the exported torch-free actor's decision for 7 UAVs
//     at once (Gaussian head: tanh(mean); Q head: argmax over the 45 rows).
#include <benchmark/benchmark.h>

#include <malloc.h>

#include "core/rng.hpp"
#include "rl/actor_model.hpp"
#include "rl/learn/learner.hpp"
#include "rl/train_config.hpp"
#include "sim/config.hpp"
#include "sim/world.hpp"
#include "support/learner_batch.hpp"

using namespace coadm;

namespace {

rl::SequenceLayout full_layout(int n) { return coadm::testing::full_size_layout(n); }

const std::string& algo_of(const benchmark::State& state) {
  return rl::algorithms().at(static_cast<size_t>(state.range(0)));
}

void BM_AlgoUpdate(benchmark::State& state) {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  const rl::SequenceLayout L = full_layout(7);
  rl::LearnerConfig cfg;
  cfg.algo = algo_of(state);
  cfg.threads = 1;
  auto learner = rl::make_learner(cfg, L);
  const int S = 256 / L.length;
  // Random actions in [-1, 1]: the value-based learners map each onto its
  // nearest row of the discrete table, which costs what table rows cost.
  const std::vector<float> items = coadm::testing::well_formed_items(L, S, 3, 0.5, /*terminals=*/false);
  const std::vector<float> w(static_cast<size_t>(S), 1.0f);
  std::vector<float> td(static_cast<size_t>(S));
  rl::RunningNormalizer on(static_cast<size_t>(L.obs_dim)), sn(static_cast<size_t>(L.state_dim));
  for (auto _ : state) {
    const rl::UpdateStats st = learner->update(items, w, on, sn, td);
    benchmark::DoNotOptimize(st.critic_loss);
  }
  state.counters["updates/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(cfg.algo);
}
BENCHMARK(BM_AlgoUpdate)->ArgName("algo")->DenseRange(0, 4)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_AlgoDecision(benchmark::State& state) {
  const std::string& algo = algo_of(state);
  const rl::SequenceLayout L = full_layout(7);
  rl::LearnerConfig cfg;
  cfg.algo = algo;
  auto learner = rl::make_learner(cfg, L);
  rl::ActorModel m(learner->actor_shape());
  learner->export_actor(m);
  Rng rng(5);
  const int B = 7;
  std::vector<float> obs(static_cast<size_t>(B * L.obs_dim)), h(static_cast<size_t>(B * 128)),
      act(static_cast<size_t>(B * 4));
  for (float& x : obs) x = static_cast<float>(rng.normal());
  std::vector<int> ids(static_cast<size_t>(B));
  for (int b = 0; b < B; ++b) ids[static_cast<size_t>(b)] = b;
  for (auto _ : state) {
    m.act(obs, ids, h, act, nullptr);
    benchmark::DoNotOptimize(act.data());
  }
  state.counters["UAV-decisions/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * B, benchmark::Counter::kIsRate);
  state.SetLabel(algo);
}
BENCHMARK(BM_AlgoDecision)->ArgName("algo")->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
