// PICO planner cost. Run: build/bench/planner_pico_bench (see bench/README.md).
//   BM_PicoSwarmReplan/0   one swarm replan (policy.act for all 7 UAVs, each an
//                          NLopt solve) in a 7-UAV multi-rotor forest of 30
//                          obstacles: time per iteration = one swarm replan,
//                          items = UAV decisions. Target <= 5 ms per swarm replan.
//   BM_PicoSwarmReplan/1   the same for 7 fixed-wings.
// The world advances one decision between timed replans (untimed), so each
// replan sees a new state and warm-starts from the previous plan, as in flight;
// the world restarts on a new random layout every 300 decisions.
#include <benchmark/benchmark.h>

#include <vector>

#include "planners/pico.hpp"
#include "sim/world.hpp"

namespace {

using namespace coadm;

void BM_PicoSwarmReplan(benchmark::State& st) {
  const auto a = st.range(0) == 0 ? sim::AirframeType::kMultirotor : sim::AirframeType::kFixedWing;
  sim::WorldConfig c = sim::default_world_config(a, sim::ScenarioType::kForest);
  c.scenario.obstacles = 30;
  c.episode.time_limit_s = 1e6;
  sim::World w(c, 1);
  w.reset();
  planners::PicoPolicy policy;
  policy.configure(w.policy_spec());
  const int n = w.n_uav();
  std::vector<float> actions(static_cast<size_t>(n * sim::kActionDim), 0.0f);
  std::vector<float> recurrent;
  const auto replan = [&] {
    for (int i = 0; i < n; ++i) {
      std::span<float> act(actions.data() + i * sim::kActionDim, sim::kActionDim);
      if (w.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      policy.act(w.observation(i), recurrent, act);
    }
  };
  const auto restart = [&] {
    w.reset();
    for (int i = 0; i < n; ++i) policy.reset(i, recurrent);
  };
  // Warm-up: a few decisions in flight.
  for (int k = 0; k < 20; ++k) {
    replan();
    w.step(actions);
  }
  int64_t decisions = 0;
  const int64_t evals0 = policy.evaluations();
  for (auto _ : st) {
    replan();
    st.PauseTiming();
    for (int i = 0; i < n; ++i) {
      decisions += w.state().status[static_cast<size_t>(i)] == sim::UavStatus::kFlying;
    }
    w.step(actions);
    if (w.episode_over() || w.state().decision > 300) restart();
    st.ResumeTiming();
  }
  st.SetItemsProcessed(decisions);
  st.counters["evals_per_decision"] =
      decisions > 0 ? static_cast<double>(policy.evaluations() - evals0) / decisions : 0.0;
  st.counters["solver_failures"] = static_cast<double>(policy.solver_failures());
  st.SetLabel(std::string(sim::to_string(a)) + " UAV-decisions, 30 obstacles");
}
BENCHMARK(BM_PicoSwarmReplan)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
