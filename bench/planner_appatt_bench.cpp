// APPATT decision cost. Run: build/bench/planner_appatt_bench (see bench/README.md).
//   BM_AppattDecision/1   replan_period 1: local map, tangent path and B-spline
//                         rebuilt at every decision (worst case)
//   BM_AppattDecision/5   the default replan period
// Seven multi-rotors fly the policy through a 30-obstacle forest (a new random
// layout every 300 decisions or episode end). Only Policy::act is timed
// (manual time); items are UAV decisions. Counters: us_per_decision (mean),
// p99_us / max_us (99th percentile / slowest single decision; the maximum
// includes buffer growth and scheduler noise), reached / crashed (UAVs per
// finished episode), replans_per_decision.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "planners/appatt.hpp"
#include "sim/world.hpp"

namespace {

using namespace coadm;
using Clock = std::chrono::steady_clock;

void BM_AppattDecision(benchmark::State& st) {
  planners::AppattParams p;
  p.replan_period = static_cast<int>(st.range(0));
  planners::AppattPolicy policy(p);
  sim::WorldConfig c =
      sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  c.scenario.obstacles = 30;
  sim::World w(c, 1);
  const int n_uav = w.n_uav();
  auto restart = [&] {
    w.reset();
    policy.configure(w.policy_spec());
    for (int i = 0; i < n_uav; ++i) policy.reset(i, {});
  };
  restart();
  std::vector<float> acts(static_cast<size_t>(n_uav * sim::kActionDim));
  int64_t decisions = 0, episodes = 0, reached = 0, crashed = 0;
  double total_s = 0.0;
  std::vector<double> times_s;  // every decision, for the percentiles (outside the timed region)
  for (auto _ : st) {
    if (w.episode_over() || w.state().decision >= 300) {
      ++episodes;
      for (auto s : w.state().status) {
        reached += s == sim::UavStatus::kDone;
        crashed += s == sim::UavStatus::kCrashed;
      }
      restart();
    }
    double iter_s = 0.0;
    std::fill(acts.begin(), acts.end(), 0.0f);
    for (int i = 0; i < n_uav; ++i) {
      if (w.state().status[static_cast<size_t>(i)] != sim::UavStatus::kFlying) continue;
      const sim::Observation obs = w.observation(i);
      std::span<float> a(acts.data() + i * sim::kActionDim, sim::kActionDim);
      const auto t0 = Clock::now();
      policy.act(obs, {}, a);
      const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
      benchmark::DoNotOptimize(a.data());
      iter_s += dt;
      times_s.push_back(dt);
      ++decisions;
    }
    st.SetIterationTime(iter_s);
    total_s += iter_s;
    w.step(acts);
  }
  st.SetItemsProcessed(decisions);
  st.counters["us_per_decision"] =
      decisions > 0 ? 1e6 * total_s / static_cast<double>(decisions) : 0.0;
  if (!times_s.empty()) {
    const size_t p99 = times_s.size() * 99 / 100;
    std::nth_element(times_s.begin(), times_s.begin() + static_cast<std::ptrdiff_t>(p99),
                     times_s.end());
    st.counters["p99_us"] = 1e6 * times_s[p99];
    st.counters["max_us"] = 1e6 * *std::max_element(times_s.begin(), times_s.end());
  }
  const double eps = static_cast<double>(std::max<int64_t>(episodes, 1));
  st.counters["reached"] = static_cast<double>(reached) / eps;
  st.counters["crashed"] = static_cast<double>(crashed) / eps;
  st.counters["replans_per_decision"] =
      decisions > 0 ? static_cast<double>(policy.replans()) / static_cast<double>(decisions) : 0.0;
  st.SetLabel("multirotor UAV-decisions, replan period " + std::to_string(st.range(0)));
}
BENCHMARK(BM_AppattDecision)->Arg(1)->Arg(5)->UseManualTime();

}  // namespace

BENCHMARK_MAIN();
