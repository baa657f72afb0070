// A well-formed experience chunk for the distributed tests: 3 items of 10
// floats with 2 keys each, two episode summaries, one graph segment of two
// 3-node frames (the ExperienceShape {run, 10, 2, 3}).
#pragma once

#include <string>

#include "edgecloud/transport.hpp"

namespace coadm::testing {

inline constexpr size_t kItem = 10, kKey = 2;
inline constexpr int kNodes = 3;

inline edgecloud::ExperienceChunk sample_chunk(bool graphs = true) {
  edgecloud::ExperienceChunk c;
  c.edge = "edge-1";
  c.policy_version = 42;
  c.env_steps = 32;
  c.uav_decisions = 60;
  c.items.count = 3;
  for (size_t i = 0; i < 3 * kItem; ++i) c.items.payload.push_back(0.25f * static_cast<float>(i) - 1.0f);
  for (size_t i = 0; i < 3 * kKey; ++i) c.items.keys.push_back(0.1f * static_cast<float>(i));
  c.items.danger = {0, 1, 0};
  c.items.loss_frames = 24;
  sim::EpisodeSummary e;
  e.env = 1;
  e.scenario_seed = 77;
  e.end = sim::EpisodeEnd::kCrash;
  e.time_s = 12.5;
  e.return_mean = -3.25;
  e.uavs_done = 2;
  e.uavs_crashed = 1;
  e.crashes[2] = 1;
  e.numerical_failures = 0;
  c.episodes = {e, e};
  c.by_expert = {1, 0};
  if (graphs) {
    edgecloud::GraphSegment g;
    g.first = 1;
    for (int f = 0; f < 2; ++f) {
      rl::predict::GraphFrame fr;
      fr.x.assign(kNodes * rl::predict::NodeFeature::kSize, 0.5f + static_cast<float>(f));
      fr.mask = {1, 1, 0};
      fr.adj.assign(kNodes * kNodes, 0.25f);
      fr.ids = {0, 1, -1};
      for (int n = 0; n < kNodes; ++n) {
        fr.pos.emplace_back(n, 2.0 * n, -1.0);
        fr.vel.emplace_back(0.5, n, 0.0);
      }
      fr.time_s = 0.5 * f;
      g.frames.push_back(fr);
    }
    c.graph_segments.push_back(g);
  }
  c.dropped_messages = 5;
  return c;
}

}  // namespace coadm::testing
