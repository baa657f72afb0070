// Training sequences for the recurrent learner: what one replay item holds.
//
// An item is one swarm's (one world's) run of F = burn_in + length + 1
// consecutive decisions of one episode, flattened to floats:
//   h0      n x hidden   actor GRU state of every UAV before frame 0 (as
//                        collected; burn-in refreshes it under the new weights)
//   frame f (f = 0..F-1), each:
//     obs        n x obs_dim   raw local observations (normalized at training time)
//     state      state_dim     raw global state
//     action     n x 4         actions taken (0 for UAVs not flying)
//     reward     n             per-UAV reward of the decision
//     alive      n             1 when the UAV was flying at this decision (acted)
//     frame_ok   1             1 for a real frame (0 = padding)
//     step_ok    1             1 when action, reward and the next frame are known
//     terminal   1             1 when no UAV flies after the decision (no bootstrap;
//                              a time-out is not terminal and bootstraps)
//     team       1             swarm-level reward of the decision (sim::TeamTerm:
//                              formation shape, conflicts, arrival): the team
//                              reward's surplus over the UAVs' own rewards
//     expert     n x 4         only when layout.expert: the action a classical
//                              planner (the expert) would take on the same local
//                              observation (0 for UAVs not flying); the target of
//                              the behaviour-cloning term (rl/learn/learner.hpp)
// Frames [0, burn_in) only warm up the GRU, frames [burn_in, burn_in + length)
// carry losses, frame F-1 is only the bootstrap target of the one before.
// An episode's first item is padded at the front with burn_in padding frames
// (zero GRU state), so every decision is trained exactly once; successive
// items overlap by burn_in + 1 frames; the last item of an episode is padded
// at the back.
//
// Routing key (Eq. 9): per UAV, the mean "closeness" 1 - range of every range
// finder ray over the item's loss frames (n x rays): items whose obstacle
// geometry resembles recent danger items are similar in this key.
// danger: any UAV crashed or came closer than c0 in a loss frame.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace coadm::rl {

struct SequenceLayout {
  int n = 0, obs_dim = 0, state_dim = 0, hidden = 128, burn_in = 4, length = 8;
  int action_dim = 4;
  int ray_offset = 0, rays = 0;  // where the range finder sits in the observation
  bool expert = false;           // frames carry expert actions

  int frames() const { return burn_in + length + 1; }
  size_t frame_size() const {
    return static_cast<size_t>(n * obs_dim + state_dim + n * action_dim + 2 * n + 4 +
                               (expert ? n * action_dim : 0));
  }
  size_t h0_size() const { return static_cast<size_t>(n * hidden); }
  size_t size() const { return h0_size() + static_cast<size_t>(frames()) * frame_size(); }
  size_t key_dim() const { return static_cast<size_t>(n * rays); }
  // Offsets inside a frame.
  size_t obs_off() const { return 0; }
  size_t state_off() const { return static_cast<size_t>(n * obs_dim); }
  size_t action_off() const { return state_off() + static_cast<size_t>(state_dim); }
  size_t reward_off() const { return action_off() + static_cast<size_t>(n * action_dim); }
  size_t alive_off() const { return reward_off() + static_cast<size_t>(n); }
  size_t frame_ok_off() const { return alive_off() + static_cast<size_t>(n); }
  size_t step_ok_off() const { return frame_ok_off() + 1; }
  size_t terminal_off() const { return frame_ok_off() + 2; }
  size_t team_off() const { return frame_ok_off() + 3; }
  size_t expert_off() const { return frame_ok_off() + 4; }  // only when expert
  size_t frame_begin(int f) const { return h0_size() + static_cast<size_t>(f) * frame_size(); }
};

// Items produced by builders, ready for a replay pool.
struct SequenceItems {
  size_t count = 0;
  std::vector<float> payload;  // count x layout.size()
  std::vector<float> keys;     // count x layout.key_dim()
  std::vector<uint8_t> danger; // count
  int64_t loss_frames = 0;     // decisions carried as losses (each counted once)
  void clear() {
    count = 0;
    payload.clear();
    keys.clear();
    danger.clear();
    loss_frames = 0;
  }
};

// Cuts one world's stream of decisions into items (see the layout above).
class SequenceBuilder {
 public:
  explicit SequenceBuilder(const SequenceLayout& layout);
  // Start of an episode: front padding, zero GRU state.
  void begin_episode();
  // The decision about to be taken: observations, global state, alive flags,
  // GRU state before acting (n x hidden), the actions and, when the layout
  // has them, the expert's actions (n x 4; empty otherwise).
  void add_decision(std::span<const float> obs, std::span<const float> state,
                    std::span<const float> alive, std::span<const float> hidden,
                    std::span<const float> action, SequenceItems& out,
                    std::span<const float> expert = {});
  // Its outcome: the UAVs' rewards and the swarm-level team reward. When the
  // episode ended, final_obs/state/alive describe where it ended; the pending
  // frames are emitted and a new episode begins.
  void add_outcome(std::span<const float> reward, float team_reward, std::span<const uint8_t> danger,
                   bool terminal, bool episode_end, std::span<const float> final_obs,
                   std::span<const float> final_state, std::span<const float> final_alive,
                   SequenceItems& out);

 private:
  struct Frame {
    std::vector<float> data;    // layout.frame_size()
    std::vector<float> hidden;  // n x hidden before acting
    bool danger = false;
  };
  Frame& push_frame();
  void emit(SequenceItems& out);

  SequenceLayout layout_;
  std::vector<Frame> window_;   // current frames, oldest first
  std::vector<Frame> spare_;    // recycled frames (no allocation in steady state)
};

}  // namespace coadm::rl
