// ORCA-3D decision cost. Run: build/bench/planner_orca_bench (see bench/README.md).
//   BM_OrcaDecision/0  one ORCA decision (local map, guidance, half-spaces,
//                      LP, action) for each of 7 multi-rotors in a forest of
//                      30 trees: UAV-decisions/s. Target <= 20 us per decision.
//   BM_OrcaDecision/1  the same for 7 fixed-wings (40 m sensing range).
// The world is flown by the policy itself between timed decisions (that
// stepping is not timed), so the decisions sample real flight states; a new
// random forest is drawn when an episode ends.
#include <benchmark/benchmark.h>

#include <chrono>
#include <vector>

#include "planners/orca.hpp"
#include "sim/world.hpp"

namespace {

using namespace coadm;

void BM_OrcaDecision(benchmark::State& st) {
  const sim::AirframeType a = st.range(0) == 0 ? sim::AirframeType::kMultirotor : sim::AirframeType::kFixedWing;
  sim::WorldConfig c = sim::default_world_config(a, sim::ScenarioType::kForest);
  c.scenario.obstacles = 30;
  sim::World w(c, 1);
  w.reset();
  planners::OrcaPolicy policy;
  policy.configure(w.policy_spec());
  const int n = w.n_uav();
  std::vector<float> actions(static_cast<size_t>(n * sim::kActionDim), 0.0f);
  int64_t decisions = 0, infeasible = 0;
  for (auto _ : st) {
    if (w.episode_over()) w.reset();
    const auto t0 = std::chrono::steady_clock::now();
    int k = 0;
    for (int i = 0; i < n; ++i) {
      std::span<float> act(actions.data() + i * sim::kActionDim, sim::kActionDim);
      if (w.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      policy.act(w.observation(i), {}, act);
      infeasible += !policy.last_feasible();
      ++k;
    }
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(actions.data());
    st.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    decisions += k;
    w.step(actions);
  }
  st.SetItemsProcessed(decisions);
  st.counters["infeasible_frac"] =
      benchmark::Counter(static_cast<double>(infeasible) / static_cast<double>(std::max<int64_t>(1, decisions)));
  st.SetLabel(std::string(sim::to_string(a)) + " UAV-decisions");
}
BENCHMARK(BM_OrcaDecision)->Arg(0)->Arg(1)->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
