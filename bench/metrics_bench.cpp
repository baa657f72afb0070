// Metrics throughput: all episode metrics of a recorded 1,000-step, 7-UAV
// episode (target <= 1 ms). Run: build/bench/metrics_bench.
#include <benchmark/benchmark.h>

#include "metrics/metrics.hpp"
#include "sim/scripted.hpp"
#include "sim/rollout.hpp"

namespace {

using namespace coadm;

// A real flight recorded at every decision: 1,000 decisions (100 s) in a
// forest, the reference controller at low speed so nobody arrives early.
sim::Trajectory record_1000() {
  sim::WorldConfig c = sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  c.scenario.length_m = 300;
  c.episode.time_limit_s = 100.0;
  sim::World w(c, 1);
  sim::TrajectoryRecorder rec;
  w.set_observer(&rec);
  w.reset(1);
  sim::PotentialFieldParams p;
  p.speed_frac = 0.5;
  sim::PotentialFieldPolicy pol(p);
  sim::rollout(w, pol);
  return rec.trajectory(w);
}

void BM_EpisodeMetrics(benchmark::State& st) {
  const sim::Trajectory t = record_1000();
  for (auto _ : st) {
    const metrics::EpisodeMetrics m = metrics::compute_episode(t);
    benchmark::DoNotOptimize(m.vssim);
  }
  st.counters["frames"] = static_cast<double>(t.n_frames());
  st.SetItemsProcessed(st.iterations());
  st.SetLabel("episodes (1,000 steps x 7 UAVs)");
}
BENCHMARK(BM_EpisodeMetrics)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
