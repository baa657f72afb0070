#include "rl/predict/record.hpp"

#include <algorithm>

namespace coadm::rl::predict {

GraphShape graph_shape(const sim::WorldConfig& cfg, int window) {
  GraphShape s;
  s.uavs = cfg.episode.n_uav;
  s.obstacles = cfg.sensor.obstacle_features;
  s.window = window;
  return s;
}

PredictorShape predictor_shape(const sim::WorldConfig& cfg, int window, int horizon) {
  const GraphScale sc = graph_scale(cfg);
  PredictorShape s;
  s.graph = graph_shape(cfg, window);
  s.horizon = horizon;
  s.cv_gain = static_cast<float>(sc.speed_mps * horizon * sc.decision_dt_s / sc.position_m);
  return s;
}

std::vector<std::vector<GraphFrame>> record_frames(sim::World& w, sim::Policy& policy,
                                                   const GraphShape& shape, const GraphScale& scale) {
  const int n = w.n_uav();
  policy.configure(w.policy_spec());
  const int rs = policy.recurrent_size();
  std::vector<float> recurrent(static_cast<size_t>(n * rs)),
      actions(static_cast<size_t>(n * sim::kActionDim));
  std::vector<GraphBuilder> builders(static_cast<size_t>(n), GraphBuilder(shape, scale));
  std::vector<std::vector<GraphFrame>> frames(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    policy.reset(i, std::span<float>(recurrent.data() + i * rs, static_cast<size_t>(rs)));
  }
  while (!w.episode_over()) {
    for (int i = 0; i < n; ++i) {
      const size_t ui = static_cast<size_t>(i);
      std::span<float> a(actions.data() + i * sim::kActionDim, sim::kActionDim);
      if (w.state().status[ui] != sim::UavStatus::kFlying) {
        std::fill(a.begin(), a.end(), 0.0f);
        continue;
      }
      const sim::Observation obs = w.observation(i);
      builders[ui].build(obs.view, frames[ui].emplace_back());
      policy.act(obs, std::span<float>(recurrent.data() + i * rs, static_cast<size_t>(rs)), a);
    }
    w.step(actions);
  }
  return frames;
}

}  // namespace coadm::rl::predict
