// APFCP decision time per UAV in a 7-UAV multi-rotor forest with 30
// obstacles (target <= 20 us). Run: build/bench/planner_apfcp_bench.
#include <benchmark/benchmark.h>

#include "planners/apfcp.hpp"
#include "sim/world.hpp"

namespace {

using namespace coadm;

void BM_ApfcpDecision(benchmark::State& st) {
  const auto airframe = st.range(0) == 0 ? sim::AirframeType::kMultirotor : sim::AirframeType::kFixedWing;
  sim::WorldConfig c = sim::default_world_config(airframe, sim::ScenarioType::kForest);
  c.scenario.obstacles = 30;
  sim::World w(c, 1);
  planners::ApfcpPolicy pol;
  pol.configure(w.policy_spec());
  std::vector<float> acts(28);
  // Fly into the forest first so obstacles are in view.
  for (int k = 0; k < 40 && !w.episode_over(); ++k) {
    for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
    w.step(acts);
  }
  int64_t n = 0;
  for (auto _ : st) {
    for (int i = 0; i < 7; ++i) pol.act(w.observation(i), {}, std::span<float>(&acts[4 * i], 4));
    benchmark::DoNotOptimize(acts.data());
    n += 7;
  }
  size_t sensed = 0;
  for (int i = 0; i < 7; ++i) sensed += w.observation(i).view.sensed_obstacles.size();
  st.counters["sensed_obstacles_per_uav"] = static_cast<double>(sensed) / 7.0;
  st.SetItemsProcessed(n);
  st.SetLabel(std::string(sim::to_string(airframe)) + " UAV-decisions");
}
BENCHMARK(BM_ApfcpDecision)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
