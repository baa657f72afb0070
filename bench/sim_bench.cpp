// Simulator throughput. Run: build/bench/sim_bench (see bench/README.md).
//   BM_PhysicsStep      one world step of 7 multi-rotors among 50 obstacles
//                       (controller, RK4 dynamics, collisions): UAV-steps/s
//   BM_Decision         the same plus a full local observation with ray
//                       sensing, rewards and global state at every decision
//                       (0.1 s = 10 physics steps): UAV-decisions/s
//   BM_VecEnv           8 or 32 worlds stepped on 1 or 2 threads: UAV-decisions/s
#include <benchmark/benchmark.h>

#include <cmath>

#include "sim/vec_env.hpp"
#include "sim/world.hpp"

namespace {

using namespace coadm::sim;

WorldConfig bench_config(AirframeType a = AirframeType::kMultirotor) {
  WorldConfig c = default_world_config(a, ScenarioType::kForest);
  c.scenario.obstacles = 50;
  c.episode.time_limit_s = 1e6;  // never time out inside a benchmark
  return c;
}

// Slow, small motions in the clear start area: every UAV keeps flying (a
// crashed UAV costs nothing, which would flatter the numbers), while the
// range finders still see the first trees.
void fill_actions(std::vector<float>& a, int k) {
  for (size_t j = 0; j < a.size(); ++j) {
    a[j] = 0.05f * std::sin(0.05f * static_cast<float>(k) + static_cast<float>(j));
  }
}

void BM_PhysicsStep(benchmark::State& st) {
  const AirframeType a = st.range(0) == 0 ? AirframeType::kMultirotor : AirframeType::kFixedWing;
  World w(bench_config(a), 1);
  std::vector<float> acts(7 * 4);
  fill_actions(acts, 0);
  w.step(acts);
  int64_t steps = 0;
  for (auto _ : st) {
    if (w.episode_over() || w.state().step > 2000) {
      st.PauseTiming();
      w.reset(1);
      w.step(acts);
      st.ResumeTiming();
    }
    w.simulate(10);  // one decision period of physics, no sensing
    steps += 10;
  }
  int flying = 0;
  for (auto s : w.state().status) flying += s == UavStatus::kFlying;
  st.counters["flying_at_end"] = flying;
  st.SetItemsProcessed(steps * 7);
  st.SetLabel(std::string(to_string(a)) + " UAV-steps");
}
BENCHMARK(BM_PhysicsStep)->Arg(0)->Arg(1);

void BM_Decision(benchmark::State& st) {
  const AirframeType a = st.range(0) == 0 ? AirframeType::kMultirotor : AirframeType::kFixedWing;
  World w(bench_config(a), 1);
  std::vector<float> acts(7 * 4);
  int64_t n = 0;
  for (auto _ : st) {
    if (w.episode_over() || w.state().decision > 100) {
      st.PauseTiming();
      w.reset();  // a new random scenario: averages over obstacle layouts
      st.ResumeTiming();
    }
    fill_actions(acts, static_cast<int>(n));
    w.step(acts);
    benchmark::DoNotOptimize(w.features().data());
    ++n;
  }
  int flying = 0;
  for (auto s : w.state().status) flying += s == UavStatus::kFlying;
  st.counters["flying_at_end"] = flying;
  st.SetItemsProcessed(n * 7);
  st.SetLabel(std::string(to_string(a)) + " UAV-decisions");
}
BENCHMARK(BM_Decision)->Arg(0)->Arg(1);

void BM_VecEnv(benchmark::State& st) {
  const int threads = static_cast<int>(st.range(0));
  const int worlds = static_cast<int>(st.range(1));
  WorldConfig c = bench_config();
  c.episode.time_limit_s = 10.0;  // auto-resets are part of the measured work
  VecEnv env(c, worlds, 1, threads);
  env.reset();
  std::vector<float> acts(static_cast<size_t>(worlds) * 7 * 4);
  int64_t n = 0;
  for (auto _ : st) {
    fill_actions(acts, static_cast<int>(n));
    env.step(acts);
    ++n;
  }
  int flying = 0;
  for (int m = 0; m < worlds; ++m) {
    for (auto s : env.world(m).state().status) flying += s == UavStatus::kFlying;
  }
  st.counters["flying_at_end"] = flying;
  st.SetItemsProcessed(n * worlds * 7);
  st.SetLabel("UAV-decisions");
}
BENCHMARK(BM_VecEnv)->ArgNames({"threads", "worlds"})->ArgsProduct({{1, 2}, {8, 32}})->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
