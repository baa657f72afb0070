// Recording the prediction network's graphs from flown episodes: every UAV's
// frames, one per decision it flies, built from its own view exactly as the
// edges and the onboard module build them (rl/predict/graph.hpp).
#pragma once

#include <vector>

#include "rl/predict/graph.hpp"
#include "rl/predict/predictor_model.hpp"
#include "sim/policy.hpp"
#include "sim/world.hpp"

namespace coadm::rl::predict {

// The graph shape of a world: its swarm size, the observation's obstacle
// count (sensor.obstacle_features) and a window of `window` frames.
GraphShape graph_shape(const sim::WorldConfig& cfg, int window);

// The predictor of a world: graph_shape(cfg, window), `horizon` decisions
// ahead, and the constant-velocity gain speed_mps H dt / position_m of its scale.
PredictorShape predictor_shape(const sim::WorldConfig& cfg, int window, int horizon = 1);

// Flies w's current episode to its end with `policy` (configured here) and
// returns per UAV its frames, oldest first.
std::vector<std::vector<GraphFrame>> record_frames(sim::World& w, sim::Policy& policy,
                                                   const GraphShape& shape, const GraphScale& scale);

}  // namespace coadm::rl::predict
