// Shared set-up of the learner tests and benchmarks: a small sequence layout
// (3 UAVs), a full-size one (the forest's observation and state), a batch of
// well-formed items with its weights, TD output and identity normalizers, and
// the exported actor's parameters.
#pragma once

#include <vector>

#include "rl/actor_model.hpp"
#include "rl/learn/learner.hpp"
#include "rl/normalizer.hpp"
#include "rl/sequence.hpp"
#include "sim/config.hpp"
#include "sim/world.hpp"
#include "support/rl_items.hpp"

namespace coadm::testing {

inline rl::SequenceLayout small_layout(int obs_dim = 12) {
  rl::SequenceLayout L;
  L.n = 3;
  L.obs_dim = obs_dim;
  L.state_dim = 7;
  L.hidden = 16;
  L.burn_in = 2;
  L.length = 4;
  L.ray_offset = 8;
  L.rays = 4;
  return L;
}

// n UAVs with the multi-rotor forest's observation, a state of 21 n + 1,
// GRU 128, sequences of 8 after 4 burn-in decisions (the configs' sizes).
inline rl::SequenceLayout full_size_layout(int n) {
  const sim::WorldConfig w = sim::resolve_world_config("multirotor", "forest", 20);
  sim::World world(w, 1);
  rl::SequenceLayout L;
  L.n = n;
  L.obs_dim = world.layout().size;
  L.state_dim = 21 * n + 1;
  L.hidden = 128;
  L.burn_in = 4;
  L.length = 8;
  L.ray_offset = world.layout().ray_offset;
  L.rays = world.layout().rays;
  return L;
}

struct LearnerBatch {
  rl::SequenceLayout L;
  std::vector<float> batch, w, td;
  rl::RunningNormalizer on, sn;
  explicit LearnerBatch(const rl::SequenceLayout& l, int count = 8)
      : L(l), batch(well_formed_items(l, count, 9, 1.0, /*terminals=*/true)), w(static_cast<size_t>(count), 1.0f),
        td(static_cast<size_t>(count)), on(static_cast<size_t>(l.obs_dim)), sn(static_cast<size_t>(l.state_dim)) {}
};

inline std::vector<float> actor_params(const rl::Learner& l) {
  rl::ActorModel m(l.actor_shape());
  l.export_actor(m);
  return m.parameters();
}

}  // namespace coadm::testing
