// Onboard decision latency (issue 11: at most 50 us per UAV decision on one
// core), through the C interface of libcoadm_onboard with the shipped
// multi-rotor actor (models/coadm-bc-multirotor-forest20/actor.pt: GRU 128,
// 131-float observation, 7 agent ids), on observations recorded from the
// forest world it was trained in (7 UAVs, 20 obstacles).
//   BM_OnboardDecision/uavs/handles: one decision for each of `uavs` UAVs,
//     each with its own recurrent state, one thread; handles = uavs: every
//     UAV its own module instance (the intended use); handles = 1: all of
//     them through one instance (one copy of the weights: what the caches
//     cost the first). Reports UAV-decisions/s (Time / uavs is the time of
//     one UAV decision).
//   BM_OnboardDecisionTail: 7 UAVs, every decision timed on its own (adds
//     the clock's ~20 ns); reports the mean, p50 and p99 per UAV decision.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "coadm/onboard.h"
#include "sim/config.hpp"
#include "sim/world.hpp"

namespace {

const std::string kActor =
    std::string(COADM_SOURCE_DIR) + "/models/coadm-bc-multirotor-forest20/actor.pt";

using Module = std::unique_ptr<coadm_onboard, decltype(&coadm_onboard_close)>;

Module open_actor() {
  coadm_onboard* m = nullptr;
  char err[512];
  if (coadm_onboard_open(kActor.c_str(), &m, err, sizeof err) != COADM_ONBOARD_OK) {
    std::fprintf(stderr, "onboard_bench: %s\n", err);
  }
  return Module(m, &coadm_onboard_close);
}

// Observations of the 7 UAVs over the first decisions of a forest episode,
// flown by the actor itself (the distribution a deployed UAV sees).
struct Recorded {
  int obs_dim = 0;
  int frames = 0;
  std::vector<float> obs;  // frames x 7 x obs_dim
};

const Recorded& recorded() {
  static const Recorded r = [] {
    Recorded out;
    coadm::sim::World world(coadm::sim::resolve_world_config("multirotor", "forest", 20), 7);
    world.reset(3);
    std::vector<Module> mods;
    for (int i = 0; i < world.n_uav(); ++i) mods.push_back(open_actor());
    coadm_onboard_info info{};
    coadm_onboard_get_info(mods[0].get(), &info);
    out.obs_dim = world.layout().size;
    std::vector<std::vector<float>> state(
        static_cast<size_t>(world.n_uav()),
        std::vector<float>(static_cast<size_t>(info.state_size), 0.0f));
    std::vector<float> actions(static_cast<size_t>(world.n_uav() * 4), 0.0f);
    for (int d = 0; d < 64 && !world.episode_over(); ++d) {
      const std::span<const float> f = world.features();
      out.obs.insert(out.obs.end(), f.begin(), f.end());
      ++out.frames;
      for (int i = 0; i < world.n_uav(); ++i) {
        const size_t u = static_cast<size_t>(i);
        coadm_onboard_decide(mods[u].get(), i, f.data() + u * static_cast<size_t>(out.obs_dim),
                             static_cast<size_t>(out.obs_dim), state[u].data(), state[u].size(),
                             actions.data() + u * 4, 4);
      }
      world.step(actions);
    }
    return out;
  }();
  return r;
}

struct Swarm {
  std::vector<Module> modules;
  std::vector<std::vector<float>> state;
  std::vector<float> action;
  // `uavs` recurrent states over `handles` module instances (UAV i uses i % handles).
  Swarm(int uavs, int handles) : action(4) {
    for (int i = 0; i < handles; ++i) modules.push_back(open_actor());
    coadm_onboard_info info{};
    coadm_onboard_get_info(modules.front().get(), &info);
    for (int i = 0; i < uavs; ++i) state.emplace_back(static_cast<size_t>(info.state_size), 0.0f);
  }
  bool ok() const {
    return std::all_of(modules.begin(), modules.end(),
                       [](const Module& m) { return m != nullptr; });
  }
  // UAV i's decision on recorded frame k.
  int decide(const Recorded& r, int k, int i) {
    const size_t u = static_cast<size_t>(i), d = static_cast<size_t>(r.obs_dim);
    const float* obs = r.obs.data() + (static_cast<size_t>(k) * 7 + u % 7) * d;
    return coadm_onboard_decide(modules[u % modules.size()].get(), i % 7, obs, d, state[u].data(),
                                state[u].size(), action.data(), action.size());
  }
};

void BM_OnboardDecision(benchmark::State& st) {
  const int uavs = static_cast<int>(st.range(0));
  const Recorded& r = recorded();
  Swarm swarm(uavs, static_cast<int>(st.range(1)));
  if (!swarm.ok() || r.frames == 0) {
    st.SkipWithError("cannot open the shipped actor");
    return;
  }
  // Warm-up: every handle through the recorded frames once.
  for (int k = 0; k < r.frames; ++k) {
    for (int i = 0; i < uavs; ++i) swarm.decide(r, k, i);
  }
  int k = 0, failed = 0;
  for (auto _ : st) {
    for (int i = 0; i < uavs; ++i) failed += swarm.decide(r, k, i) != COADM_ONBOARD_OK;
    benchmark::DoNotOptimize(swarm.action.data());
    k = (k + 1) % r.frames;
  }
  if (failed > 0) st.SkipWithError("a decision failed");
  const double n = static_cast<double>(st.iterations()) * uavs;
  st.counters["UAV-decisions/s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_OnboardDecision)
    ->ArgNames({"uavs", "handles"})
    ->Args({1, 1})
    ->Args({7, 7})
    ->Args({7, 1})
    ->Unit(benchmark::kMicrosecond);

void BM_OnboardDecisionTail(benchmark::State& st) {
  const Recorded& r = recorded();
  Swarm swarm(7, 7);
  if (!swarm.ok() || r.frames == 0) {
    st.SkipWithError("cannot open the shipped actor");
    return;
  }
  for (int k = 0; k < r.frames; ++k) {
    for (int i = 0; i < 7; ++i) swarm.decide(r, k, i);
  }
  std::vector<double> us;
  us.reserve(1 << 20);
  int k = 0;
  for (auto _ : st) {
    for (int i = 0; i < 7; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      swarm.decide(r, k, i);
      const auto t1 = std::chrono::steady_clock::now();
      if (us.size() < us.capacity())
        us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    k = (k + 1) % r.frames;
  }
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  double sum = 0;
  for (double x : us) sum += x;
  auto at = [&](double q) {
    return us[std::min(us.size() - 1, static_cast<size_t>(q * static_cast<double>(us.size())))];
  };
  st.counters["mean_us"] = sum / static_cast<double>(us.size());
  st.counters["p50_us"] = at(0.50);
  st.counters["p99_us"] = at(0.99);
}
BENCHMARK(BM_OnboardDecisionTail)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
