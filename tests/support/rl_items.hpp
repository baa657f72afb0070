// Random but well-formed replay items (rl/sequence.hpp layout) for learner
// tests and benchmarks: N(0, scale) observations, states and rewards, tanh
// actions, every UAV alive, every frame real, the last frame bootstrap only;
// with terminals, every other item ends (terminal) at its last loss frame.
#pragma once

#include <cmath>
#include <vector>

#include "core/rng.hpp"
#include "rl/sequence.hpp"

namespace coadm::testing {

inline std::vector<float> well_formed_items(const rl::SequenceLayout& L, int count, uint64_t seed,
                                            double scale, bool terminals) {
  Rng rng(seed);
  std::vector<float> v(static_cast<size_t>(count) * L.size());
  for (float& x : v) x = static_cast<float>(rng.normal() * scale);
  for (int s = 0; s < count; ++s) {
    float* item = v.data() + static_cast<size_t>(s) * L.size();
    for (int f = 0; f < L.frames(); ++f) {
      float* fr = item + L.frame_begin(f);
      for (size_t k = 0; k < static_cast<size_t>(L.n * L.action_dim); ++k) {
        fr[L.action_off() + k] = std::tanh(fr[L.action_off() + k]);
      }
      for (size_t i = 0; i < static_cast<size_t>(L.n); ++i) fr[L.alive_off() + i] = 1.0f;
      fr[L.frame_ok_off()] = 1.0f;
      fr[L.step_ok_off()] = f + 1 < L.frames() ? 1.0f : 0.0f;
      fr[L.terminal_off()] = (terminals && s % 2 == 0 && f == L.frames() - 2) ? 1.0f : 0.0f;
      fr[L.team_off()] = 0.0f;  // no swarm-level surplus unless a test sets one
    }
  }
  return v;
}

}  // namespace coadm::testing
