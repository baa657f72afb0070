#include "rl/predict/graph.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "planners/apfcp.hpp"
#include "rl/predict/record.hpp"

namespace coadm::rl::predict {

namespace {
using Eigen::Vector3d;
using F = NodeFeature;

GraphScale unit_scale() {
  GraphScale s;
  s.position_m = 10.0;
  s.edge_range_m = 10.0;
  s.speed_mps = 2.0;
  s.accel_mps2 = 4.0;
  s.rate_rps = 1.0;
  s.decision_dt_s = 0.1;
  return s;
}
}  // namespace

// D^-1/2 (A + I) D^-1/2 on a hand-made graph: 0-1 weight 0.5, 1-2 weight
// 0.25, node 3 absent (its weights must be ignored, its row and column zero).
TEST(PredictGraph, NormalizedAdjacencyIsExactAndIgnoresAbsentNodes) {
  const int n = 4;
  std::vector<float> w(16, 0.0f);
  auto set = [&](int i, int j, float v) { w[i * n + j] = w[j * n + i] = v; };
  set(0, 1, 0.5f);
  set(1, 2, 0.25f);
  set(0, 3, 0.9f);
  set(2, 3, 0.9f);
  const std::vector<float> mask = {1, 1, 1, 0};
  std::vector<float> a(16, -1.0f);
  normalize_adjacency(w, mask, n, a);
  const double d0 = 1.5, d1 = 1.75, d2 = 1.25;
  EXPECT_NEAR(a[0 * n + 0], 1.0 / d0, 1e-7);
  EXPECT_NEAR(a[1 * n + 1], 1.0 / d1, 1e-7);
  EXPECT_NEAR(a[2 * n + 2], 1.0 / d2, 1e-7);
  EXPECT_NEAR(a[0 * n + 1], 0.5 / std::sqrt(d0 * d1), 1e-7);
  EXPECT_NEAR(a[1 * n + 0], 0.5 / std::sqrt(d0 * d1), 1e-7);
  EXPECT_NEAR(a[1 * n + 2], 0.25 / std::sqrt(d1 * d2), 1e-7);
  EXPECT_EQ(a[0 * n + 2], 0.0f);
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(a[3 * n + k], 0.0f) << k;
    EXPECT_EQ(a[k * n + 3], 0.0f) << k;
  }
}

TEST(PredictGraph, AssociationWeightFallsWithDistanceAndStopsAtTheRange) {
  EXPECT_DOUBLE_EQ(association_weight(0.0, 10.0), 1.0);
  EXPECT_NEAR(association_weight(5.0, 10.0), std::exp(-0.5), 1e-12);  // one sigma
  EXPECT_GT(association_weight(9.99, 10.0), 0.0);
  EXPECT_EQ(association_weight(10.0, 10.0), 0.0);
  EXPECT_EQ(association_weight(30.0, 10.0), 0.0);
}

// A hand-made view: self at its index, a neighbour heard at index 3, one
// obstacle; features in the formation frame, acceleration from the previous frame.
TEST(PredictGraph, FramesPutEveryNodeAtItsSlotWithItsFeatures) {
  GraphShape shape;
  shape.uavs = 4;
  shape.obstacles = 2;
  shape.window = 3;
  const GraphScale sc = unit_scale();
  GraphBuilder b(shape, sc);
  sim::LocalView v;
  v.uav = 1;
  v.formation_heading = M_PI / 2;  // formation x = world +y
  v.pos = {0, 0, 5};
  v.vel = {0, 1, 0};
  v.omega = {0, 0, 0.5};
  const std::vector<sim::NeighbourInfo> nbrs = {{3, Vector3d(0, 4, 0), Vector3d(1, 0, 0), 0.0}};
  v.neighbours = nbrs;
  std::vector<sim::LocalView::ObstaclePoint> obs = {{Vector3d(-2, 0, 5), 1.5, 17}};
  v.nearest_obstacles = obs;
  GraphFrame f1, f2;
  b.build(v, f1);
  EXPECT_EQ(f1.mask, (std::vector<float>{0, 1, 0, 1, 1, 0}));
  EXPECT_EQ(f1.ids, (std::vector<int>{-1, 1, -1, 3, 17, -1}));
  const float* self = f1.x.data() + 1 * F::kSize;
  const float* nb = f1.x.data() + 3 * F::kSize;
  const float* ob = f1.x.data() + 4 * F::kSize;
  EXPECT_FLOAT_EQ(self[F::kPos], 0.0f);
  EXPECT_FLOAT_EQ(self[F::kVel + 0], 0.5f);  // 1 m/s along formation x, / 2 m/s
  EXPECT_NEAR(self[F::kVel + 1], 0.0f, 1e-7);
  EXPECT_FLOAT_EQ(self[F::kRate + 2], 0.5f);
  EXPECT_FLOAT_EQ(self[F::kType + 0], 1.0f);
  EXPECT_FLOAT_EQ(nb[F::kPos + 0], 0.4f);  // 4 m ahead / 10 m
  EXPECT_NEAR(nb[F::kVel + 1], -0.5f, 1e-6);  // world +x is formation -y; v = (1, 1, 0)
  EXPECT_FLOAT_EQ(nb[F::kType + 1], 1.0f);
  EXPECT_NEAR(ob[F::kPos + 1], 0.2f, 1e-6);  // world -x is formation +y
  EXPECT_FLOAT_EQ(ob[F::kType + 2], 1.0f);
  for (int a = 0; a < 3; ++a) EXPECT_EQ(self[F::kAcc + a], 0.0f);  // first frame
  // Self and neighbour 4 m apart: one edge, weight exp(-0.32); the obstacle is 2 m from self.
  const int n = shape.nodes();
  const double w13 = association_weight(4.0, 10.0), w14 = association_weight(2.0, 10.0),
               w34 = association_weight(std::hypot(4.0, 2.0), 10.0);
  const double d1 = 1 + w13 + w14, d3 = 1 + w13 + w34;
  EXPECT_NEAR(f1.adj[1 * n + 3], w13 / std::sqrt(d1 * d3), 1e-6);
  EXPECT_EQ(f1.adj[0 * n + 0], 0.0f);

  // Next decision: self sped up by 0.4 m/s along formation x.
  v.vel = {0, 1.4, 0};
  v.neighbours = {};
  v.nearest_obstacles = {};
  b.build(v, f2);
  EXPECT_NEAR(f2.x[1 * F::kSize + F::kAcc + 0], 0.4 / 0.1 / 4.0, 1e-5);
  EXPECT_EQ(f2.mask[3], 0.0f);  // not heard now

  // Window of three frames with two pushed: one empty padding frame first.
  std::vector<float> x(shape.window * shape.frame_floats()), adj(shape.window * n * n),
      mask(shape.window * n);
  const GraphFrame* ptrs[] = {&f1, &f2};
  write_window(ptrs, shape, x, adj, mask);
  for (int q = 0; q < n; ++q) EXPECT_EQ(mask[q], 0.0f);
  EXPECT_EQ(mask[n + 3], 1.0f);
  EXPECT_EQ(mask[2 * n + 3], 0.0f);

  // Targets: self moved, the neighbour is gone (masked), the obstacle stayed.
  std::vector<float> target(n * kTargetSize), tmask(n), cv(n * kTargetSize);
  f2.pos[1] = f1.pos[1] + Vector3d(0.12, 0, 0);
  prediction_target(f1, f2, shape, sc, target, tmask);
  EXPECT_EQ(tmask, (std::vector<float>{0, 1, 0, 0, 0, 0}));  // obstacle not sensed in f2
  EXPECT_NEAR(target[1 * kTargetSize + 0], 0.012, 1e-6);
  EXPECT_NEAR(target[1 * kTargetSize + 3], 0.2, 1e-6);
  constant_velocity_prediction(f1, shape, sc, 1, cv);
  EXPECT_NEAR(cv[1 * kTargetSize + 0], 1.0 * 0.1 / 10.0, 1e-7);
  EXPECT_EQ(cv[1 * kTargetSize + 3], 0.0f);
}

// Frames recorded from a flown forest episode: every UAV has one per decision
// it flew, its own node present, and the neighbours it hears present.
TEST(PredictGraph, RecordedFramesFollowTheViews) {
  const sim::WorldConfig c =
      sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kForest);
  sim::World w(c, 3);
  w.reset(3);
  planners::ApfcpPolicy apfcp;
  const GraphShape shape = graph_shape(c, 8);
  const auto frames = record_frames(w, apfcp, shape, graph_scale(c));
  ASSERT_EQ(static_cast<int>(frames.size()), c.episode.n_uav);
  for (int i = 0; i < c.episode.n_uav; ++i) {
    ASSERT_GT(frames[static_cast<size_t>(i)].size(), 50u);
    int heard = 0;
    for (const GraphFrame& f : frames[static_cast<size_t>(i)]) {
      EXPECT_EQ(f.mask[static_cast<size_t>(i)], 1.0f);
      EXPECT_EQ(f.x[static_cast<size_t>(i) * F::kSize + F::kType], 1.0f);
      for (int j = 0; j < shape.uavs; ++j) heard += j != i && f.mask[static_cast<size_t>(j)] > 0;
    }
    EXPECT_GT(heard, 0) << "UAV " << i << " never heard a neighbour";
  }
  PredictionSamples s;
  s.shape = shape;
  s.add_episode(frames[0], graph_scale(c));
  EXPECT_EQ(s.count, frames[0].size() - 1);
  EXPECT_EQ(s.x.size(), s.count * s.x_size());
}

}  // namespace coadm::rl::predict
