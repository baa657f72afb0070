#include "rl/nets/predictor_net.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <vector>

#include "core/error.hpp"
#include "planners/apfcp.hpp"
#include "rl/predict/record.hpp"

namespace coadm::rl::predict {

namespace {
using F = NodeFeature;

PredictorShape small_shape() {
  PredictorShape s;
  s.graph.uavs = 4;
  s.graph.obstacles = 2;
  s.graph.window = 3;
  s.gcn_hidden = 8;
  s.lstm_hidden = 6;
  s.cv_gain = 0.7f;
  return s;
}

// B random windows: random features, masks with absent nodes, and the
// normalized adjacency of random weights.
struct Windows {
  std::vector<float> x, adj, mask;
};
Windows random_windows(const GraphShape& g, int batch, Rng& rng) {
  const int T = g.window, n = g.nodes();
  Windows w;
  w.x.resize(static_cast<size_t>(batch * T * n * F::kSize));
  w.adj.resize(static_cast<size_t>(batch * T * n * n));
  w.mask.resize(static_cast<size_t>(batch * T * n));
  for (float& v : w.x) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  std::vector<float> weights(static_cast<size_t>(n * n));
  for (int f = 0; f < batch * T; ++f) {
    std::span<float> m(w.mask.data() + f * n, static_cast<size_t>(n));
    for (float& v : m) v = rng.uniform() < 0.75 ? 1.0f : 0.0f;
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        weights[i * n + j] = weights[j * n + i] = static_cast<float>(rng.uniform());
      }
      weights[i * n + i] = 0.0f;
    }
    normalize_adjacency(weights, m, n,
                        std::span<float>(w.adj.data() + f * n * n, static_cast<size_t>(n * n)));
  }
  return w;
}

torch::Tensor tensor(std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
}

// The residual layer starts at zero; a random one makes the decoder count.
void randomize_decoder(PredictorNet& net) {
  torch::NoGradGuard g;
  for (auto& p : net->named_parameters()) {
    if (p.key().rfind("dec.", 0) == 0) p.value().uniform_(-0.5, 0.5);
  }
}

PredictorModel exported(PredictorNet& net) {
  PredictorModel m(net->shape());
  export_predictor_weights(*net, m);
  return m;
}
}  // namespace

// The Eigen inference equals the libtorch network, embedding included.
TEST(Predictor, EigenInferenceEqualsLibtorch) {
  const PredictorShape s = small_shape();
  torch::manual_seed(3);
  PredictorNet net(s);
  randomize_decoder(net);
  const PredictorModel model = exported(net);
  Rng rng(5);
  const int B = 5, T = s.graph.window, n = s.graph.nodes();
  Windows w = random_windows(s.graph, B, rng);
  torch::NoGradGuard g;
  const PredictorOutput ref = net->forward(tensor(w.x, {B, T, n, F::kSize}),
                                           tensor(w.adj, {B, T, n, n}), tensor(w.mask, {B, T, n}));
  std::vector<float> out(static_cast<size_t>(B * n * kTargetSize)),
      emb(static_cast<size_t>(B * n * s.lstm_hidden));
  model.forward(w.x, w.adj, w.mask, out, emb);
  const float* r = ref.prediction.contiguous().data_ptr<float>();
  const float* e = ref.embedding.contiguous().data_ptr<float>();
  for (size_t k = 0; k < out.size(); ++k) EXPECT_NEAR(out[k], r[k], 1e-5) << k;
  for (size_t k = 0; k < emb.size(); ++k) EXPECT_NEAR(emb[k], e[k], 1e-5) << k;
  // Nodes absent in the last frame predict nothing.
  for (int b = 0; b < B; ++b) {
    for (int q = 0; q < n; ++q) {
      if (w.mask[static_cast<size_t>((b * T + T - 1) * n + q)] > 0) continue;
      for (int a = 0; a < kTargetSize; ++a) {
        EXPECT_EQ(out[static_cast<size_t>((b * n + q) * kTargetSize + a)], 0.0f);
      }
    }
  }
}

// Permuting the nodes of every frame permutes the predictions, and the
// features of an absent node change nothing.
TEST(Predictor, EquivariantInNodeOrderAndBlindToAbsentNodes) {
  const PredictorShape s = small_shape();
  torch::manual_seed(4);
  PredictorNet net(s);
  randomize_decoder(net);
  const PredictorModel model = exported(net);
  Rng rng(6);
  const int B = 3, T = s.graph.window, n = s.graph.nodes();
  Windows w = random_windows(s.graph, B, rng);
  std::vector<float> out(static_cast<size_t>(B * n * kTargetSize)), out_p(out.size());
  model.forward(w.x, w.adj, w.mask, out);

  std::vector<int> perm(static_cast<size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  std::reverse(perm.begin(), perm.end());
  std::swap(perm[0], perm[2]);
  Windows p = w;
  for (int f = 0; f < B * T; ++f) {
    for (int q = 0; q < n; ++q) {
      const int src = perm[static_cast<size_t>(q)];
      p.mask[static_cast<size_t>(f * n + q)] = w.mask[static_cast<size_t>(f * n + src)];
      for (int k = 0; k < F::kSize; ++k) {
        p.x[static_cast<size_t>((f * n + q) * F::kSize + k)] =
            w.x[static_cast<size_t>((f * n + src) * F::kSize + k)];
      }
      for (int r = 0; r < n; ++r) {
        p.adj[static_cast<size_t>(f * n * n + q * n + r)] =
            w.adj[static_cast<size_t>(f * n * n + src * n + perm[static_cast<size_t>(r)])];
      }
    }
  }
  model.forward(p.x, p.adj, p.mask, out_p);
  for (int b = 0; b < B; ++b) {
    for (int q = 0; q < n; ++q) {
      for (int a = 0; a < kTargetSize; ++a) {
        EXPECT_NEAR(out_p[static_cast<size_t>((b * n + q) * kTargetSize + a)],
                    out[static_cast<size_t>((b * n + perm[static_cast<size_t>(q)]) * kTargetSize + a)],
                    1e-5);
      }
    }
  }

  // Garbage in the features of absent nodes: the same output.
  Windows g = w;
  int absent = 0;
  for (size_t k = 0; k < g.mask.size(); ++k) {
    if (g.mask[k] > 0) continue;
    ++absent;
    for (int f = 0; f < F::kSize; ++f) g.x[k * F::kSize + static_cast<size_t>(f)] = 100.0f;
  }
  ASSERT_GT(absent, 0);
  std::vector<float> out_g(out.size());
  model.forward(g.x, g.adj, g.mask, out_g);
  for (size_t k = 0; k < out.size(); ++k) EXPECT_NEAR(out_g[k], out[k], 1e-6) << k;
}

namespace {
// Every UAV's samples from `episodes` forest episodes flown by APFCP.
PredictionSamples record(const sim::WorldConfig& c, const GraphShape& shape, uint64_t seed,
                         int episodes) {
  PredictionSamples s;
  s.shape = shape;
  s.horizon = 1;
  planners::ApfcpPolicy apfcp;
  for (int e = 0; e < episodes; ++e) {
    sim::World w(c, seed + static_cast<uint64_t>(e));
    w.reset(seed + static_cast<uint64_t>(e));
    for (const auto& frames : record_frames(w, apfcp, shape, graph_scale(c))) {
      s.add_episode(frames, graph_scale(c));
    }
  }
  return s;
}
}  // namespace

// Trained on recorded trajectories, the loss falls from the constant-velocity
// starting point, and on held-out episodes the network beats the
// constant-velocity predictor.
TEST(Predictor, LearnsRecordedTrajectoriesAndBeatsConstantVelocity) {
  sim::WorldConfig c =
      sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  c.scenario.obstacles = 20;
  const PredictorShape s = predictor_shape(c, 4);
  ASSERT_GT(s.cv_gain, 0.0f);
  const PredictionSamples train = record(c, s.graph, 100, 2);
  const PredictionSamples held_out = record(c, s.graph, 200, 1);
  ASSERT_GT(train.count, 1000u);
  PredictorTrainer trainer(s, 3e-3, 7);
  Rng rng(8);
  const double before = trainer.loss(train);
  // An untrained network is the constant-velocity predictor (zero residual).
  EXPECT_NEAR(before, PredictorTrainer::constant_velocity_loss(train), 1e-6);
  for (int k = 0; k < 300; ++k) trainer.update(train, 64, rng);
  const double after = trainer.loss(train);
  const double held = trainer.loss(held_out);
  const double cv = PredictorTrainer::constant_velocity_loss(held_out);
  std::printf("predictor MSE: train %.3g -> %.3g; held-out %.3g, constant velocity %.3g (%zu/%zu samples)\n",
              before, after, held, cv, train.count, held_out.count);
  EXPECT_LT(after, 0.92 * before);  // it learns what constant velocity misses
  EXPECT_LT(held, 0.95 * cv);
}

}  // namespace coadm::rl::predict

namespace coadm::rl::predict {

// The online predictor keeps the newest `capacity` windows, trains on them,
// and its checkpoint restores the network and the optimizer exactly.
TEST(Predictor, OnlineBufferIsAFifoAndItsCheckpointRestoresTraining) {
  sim::WorldConfig c =
      sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  c.scenario.obstacles = 20;
  PredictorShape s = predictor_shape(c, 4);
  s.gcn_hidden = 16;
  s.lstm_hidden = 16;
  const GraphScale sc = graph_scale(c);
  sim::World w(c, 11);
  w.reset(11);
  planners::ApfcpPolicy apfcp;
  const auto frames = record_frames(w, apfcp, s.graph, sc);
  OnlinePredictor p(s, sc, 1e-3, 300, 5);
  Rng rng(1);
  EXPECT_TRUE(std::isnan(p.update(64, rng).loss));  // empty buffer: no step
  for (const auto& f : frames) p.add_episode(f);
  ASSERT_EQ(p.samples().count, 300u);  // far more windows were added
  // The ring's newest window is the last one of the last UAV's episode.
  PredictionSamples last;
  last.shape = s.graph;
  last.add_episode(frames.back(), sc);
  const size_t newest = (p.samples().next + 299) % 300;
  for (size_t k = 0; k < last.target_size(); ++k) {
    ASSERT_EQ(p.samples().target[newest * last.target_size() + k],
              last.target[(last.count - 1) * last.target_size() + k]);
  }
  for (int k = 0; k < 20; ++k) {
    const PredictorStep st = p.update(32, rng);
    EXPECT_TRUE(std::isfinite(st.loss) && std::isfinite(st.constant_velocity_loss));
  }
  EXPECT_EQ(p.steps(), 20u);

  std::stringstream ckpt;
  p.save(ckpt);
  OnlinePredictor q(s, sc, 1e-3, 300, 99);  // other initial weights
  for (const auto& f : frames) q.add_episode(f);
  q.load(ckpt);
  EXPECT_EQ(q.model().parameters(), p.model().parameters());
  Rng r1(7), r2(7);
  EXPECT_DOUBLE_EQ(p.update(32, r1).loss, q.update(32, r2).loss);
  EXPECT_EQ(q.model().parameters(), p.model().parameters());  // same Adam state, same step
  std::stringstream junk("not a checkpoint");
  EXPECT_THROW(q.load(junk), UserError);
}

}  // namespace coadm::rl::predict
