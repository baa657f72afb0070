// Learner benchmarks (issue 4): learner update, actor inference, collection.
//   BM_LearnerUpdate/agents/threads: one update on 256 transitions (32 sequences of 8
//     decisions + 4 burn-in) for 7 agents, full-size observation and state.
//   BM_ActorInference/B: the deployed (torch-free) actor, one decision for B UAVs,
//     with the vector kernel this CPU gets (ActorModel::kernel(), in the label);
//     BM_ActorInferencePortable/B: the same with the portable (SSE) kernel.
//   BM_Collection/threads/predictor: collector step of 8 worlds x 7 UAVs (physics,
//     sensing, rewards, batched inference, sequence building); UAV-decisions/s.
//     predictor 1: with the prediction network (graph frames of every UAV, one
//     predictor batch, 32-float embeddings in the actor input, rewards at the
//     predicted state): the edge's cost of the predictor.
//   BM_DeployedDecision/predictor: one UAV's decision through ActorPolicy, the
//     path of the harness and the onboard module (predictor 1: its graph frame,
//     the predictor over its window of 8, the actor on observation + embedding).
#include <benchmark/benchmark.h>

#include <malloc.h>

#include "core/rng.hpp"
#include "rl/actor_model.hpp"
#include "edgecloud/collector.hpp"
#include "rl/learn/learner.hpp"
#include "rl/predict/record.hpp"
#include "sim/config.hpp"
#include "sim/world.hpp"
#include "support/learner_batch.hpp"

using namespace coadm;

namespace {

rl::SequenceLayout full_layout(int n) { return coadm::testing::full_size_layout(n); }

void BM_LearnerUpdate(benchmark::State& state) {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  const int n = static_cast<int>(state.range(0));
  const rl::SequenceLayout L = full_layout(n);
  rl::LearnerConfig cfg;
  cfg.threads = static_cast<int>(state.range(1));
  rl::CoadmLearner learner(cfg, L);
  const int S = 256 / L.length;
  const std::vector<float> items = coadm::testing::well_formed_items(L, S, 3, 0.5, /*terminals=*/false);
  const std::vector<float> w(static_cast<size_t>(S), 1.0f);
  std::vector<float> td(static_cast<size_t>(S));
  rl::RunningNormalizer on(static_cast<size_t>(L.obs_dim)), sn(static_cast<size_t>(L.state_dim));
  for (auto _ : state) {
    const rl::UpdateStats st = learner.update(items, w, on, sn, td);
    benchmark::DoNotOptimize(st.critic_loss);
  }
  state.counters["updates/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["transitions/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * S * L.length, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LearnerUpdate)->ArgNames({"agents", "threads"})->Args({7, 1})->Args({7, 2})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ActorInference(benchmark::State& state) {
  const int B = static_cast<int>(state.range(0));
  const rl::SequenceLayout L = full_layout(7);
  rl::ActorModel m(rl::ActorShape{L.obs_dim, 7, 128, 4});
  Rng rng(5);
  std::vector<float> p(m.parameters().size());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.05);
  m.set_parameters(p);
  std::vector<float> obs(static_cast<size_t>(B * L.obs_dim)), h(static_cast<size_t>(B * 128)),
      act(static_cast<size_t>(B * 4));
  for (float& x : obs) x = static_cast<float>(rng.normal());
  std::vector<int> ids(static_cast<size_t>(B));
  for (int b = 0; b < B; ++b) ids[static_cast<size_t>(b)] = b % 7;
  for (auto _ : state) {
    m.act(obs, ids, h, act, nullptr);
    benchmark::DoNotOptimize(act.data());
  }
  state.counters["UAV-decisions/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * B, benchmark::Counter::kIsRate);
  state.SetLabel(rl::ActorModel::kernel());
}
BENCHMARK(BM_ActorInference)->Arg(1)->Arg(7)->Arg(56)->Unit(benchmark::kMicrosecond);

void BM_ActorInferencePortable(benchmark::State& state) {
  const std::string chosen = rl::ActorModel::kernel();
  rl::ActorModel::use_kernel("portable");
  BM_ActorInference(state);
  rl::ActorModel::use_kernel(chosen);
}
BENCHMARK(BM_ActorInferencePortable)->Arg(7)->Unit(benchmark::kMicrosecond);

// A sink that drops what it gets and a source with one fixed actor.
struct NullSink : edgecloud::ExperienceSink {
  bool push(edgecloud::ExperienceChunk&&) override { return true; }
};
struct FixedSource : edgecloud::PolicySource {
  edgecloud::PolicySnapshot snap;
  std::optional<edgecloud::PolicySnapshot> latest(uint64_t) override { return std::nullopt; }
  std::optional<edgecloud::PolicySnapshot> wait_first() override { return snap; }
};

// The predictor of the full configurations: window 8, G = L = 16.
constexpr int kEmbedding = 16;

// A random full-size actor, with a random predictor when asked.
rl::ActorModel bench_actor(const sim::WorldConfig& w, bool predictor) {
  sim::World probe(w, 1);
  const int L = predictor ? kEmbedding : 0;
  rl::ActorModel m(rl::ActorShape{probe.layout().size + L, 7, 128, 4});
  m.airframe = "multirotor";
  Rng rng(5);
  std::vector<float> p(m.parameters().size());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.05);
  m.set_parameters(p);
  if (predictor) {
    rl::predict::PredictorShape ps = rl::predict::predictor_shape(w, 8);
    ps.gcn_hidden = ps.lstm_hidden = kEmbedding;
    rl::ActorPredictor ap{rl::predict::PredictorModel(ps), rl::predict::graph_scale(w), true};
    std::vector<float> q(ps.parameter_count());
    for (float& x : q) x = static_cast<float>(rng.normal() * 0.1);
    ap.model.set_parameters(q);
    m.predictor = std::move(ap);
  }
  return m;
}

void BM_Collection(benchmark::State& state) {
  const sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 20);
  const bool predictor = state.range(1) != 0;
  const rl::ActorModel m = bench_actor(w, predictor);
  NullSink sink;
  FixedSource src;
  src.snap = edgecloud::PolicySnapshot{1, m.to_bundle().serialize()};
  edgecloud::CollectorConfig cc;
  cc.num_envs = 8;
  cc.threads = static_cast<int>(state.range(0));
  if (predictor) {
    cc.predictor.on = true;
    cc.predictor.embedding_dim = kEmbedding;
    cc.predictor.reward_blend = 1.0;  // rewards at the predicted state
  }
  edgecloud::Collector col(w, cc, sink, src);
  int64_t decisions = 0;
  for (auto _ : state) {
    col.step();
    decisions += 8 * 7;
  }
  state.counters["UAV-decisions/s"] = benchmark::Counter(static_cast<double>(decisions), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Collection)->ArgNames({"threads", "predictor"})->Args({1, 0})->Args({2, 0})->Args({1, 1})->Args({2, 1})->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_DeployedDecision(benchmark::State& state) {
  const sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 20);
  sim::World world(w, 1);
  world.reset(1);
  rl::ActorPolicy policy(bench_actor(w, state.range(0) != 0));
  policy.configure(world.policy_spec());
  std::vector<float> h(128), a(4);
  policy.reset(0, h);
  const sim::Observation o = world.observation(0);
  for (auto _ : state) {
    policy.act(o, h, a);  // a frame joins UAV 0's window every call, as at every decision
    benchmark::DoNotOptimize(a.data());
  }
  state.counters["UAV-decisions/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DeployedDecision)->ArgNames({"predictor"})->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
