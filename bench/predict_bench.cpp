// Prediction network benchmarks (rl/predict):
//   BM_PredictorInference/B: the torch-free (Eigen) predictor, one prediction
//     for B UAVs (each its own graph of 7 UAV + 4 obstacle nodes over a window
//     of 8 frames), the deployed path; UAV-predictions/s.
//   BM_PredictorUpdate/B: one libtorch training step (forward, MSE, backward,
//     Adam) on a batch of B windows (32: the configured predictor_batch, one per
//     learner update); windows/s.
//   BM_GraphFrame: building one UAV's frame from its view (forest, 20 obstacles).
#include <benchmark/benchmark.h>

#include "core/rng.hpp"
#include "planners/apfcp.hpp"
#include "rl/nets/predictor_net.hpp"
#include "rl/predict/record.hpp"
#include "sim/config.hpp"

using namespace coadm;
using namespace coadm::rl::predict;

namespace {

// The configured predictor (configs/train/coadm-*.yaml): window 8, G = L = 16.
PredictorShape bench_shape() {
  PredictorShape s = predictor_shape(sim::resolve_world_config("multirotor", "forest", 20), 8);
  s.gcn_hidden = s.lstm_hidden = 16;
  return s;
}

// B windows recorded from one forest episode flown by APFCP.
PredictionSamples bench_samples(const PredictorShape& s) {
  const sim::WorldConfig c = sim::resolve_world_config("multirotor", "forest", 20);
  sim::World w(c, 1);
  w.reset(1);
  planners::ApfcpPolicy apfcp;
  PredictionSamples out;
  out.shape = s.graph;
  for (const auto& f : record_frames(w, apfcp, s.graph, graph_scale(c))) out.add_episode(f, graph_scale(c));
  return out;
}

void BM_PredictorInference(benchmark::State& state) {
  const int B = static_cast<int>(state.range(0));
  const PredictorShape s = bench_shape();
  const PredictionSamples data = bench_samples(s);
  PredictorModel m(s);
  Rng rng(5);
  std::vector<float> p(s.parameter_count());
  for (float& x : p) x = static_cast<float>(rng.normal() * 0.1);
  m.set_parameters(p);
  const size_t b = static_cast<size_t>(B);
  // B consecutive recorded windows (real masks and adjacency).
  std::span<const float> x(data.x.data(), b * data.x_size()), adj(data.adj.data(), b * data.adj_size()),
      mask(data.mask.data(), b * data.mask_size());
  std::vector<float> out(b * data.target_size());
  for (auto _ : state) {
    m.forward(x, adj, mask, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * B);
}
BENCHMARK(BM_PredictorInference)->Arg(1)->Arg(7);

void BM_PredictorUpdate(benchmark::State& state) {
  torch::set_num_threads(1);
  const PredictorShape s = bench_shape();
  const PredictionSamples data = bench_samples(s);
  PredictorTrainer t(s, 1e-3, 1);
  Rng rng(2);
  for (auto _ : state) benchmark::DoNotOptimize(t.update(data, static_cast<int>(state.range(0)), rng));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_PredictorUpdate)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond);

void BM_GraphFrame(benchmark::State& state) {
  const sim::WorldConfig c = sim::resolve_world_config("multirotor", "forest", 20);
  sim::World w(c, 1);
  w.reset(1);
  GraphBuilder b(graph_shape(c, 8), graph_scale(c));
  GraphFrame f;
  const sim::Observation o = w.observation(0);
  for (auto _ : state) {
    b.build(o.view, f);
    benchmark::DoNotOptimize(f.adj.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GraphFrame);

}  // namespace

BENCHMARK_MAIN();
