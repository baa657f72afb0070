// What every libtorch learner of rl/learn shares (internal; torch header):
// the device choice, target-network helpers, the staging of a batch of
// sequence items (rl/sequence.hpp) into (time, batch, ...) tensors, the
// recurrent unroll with burn-in, and the checkpoint archive.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "rl/normalizer.hpp"
#include "rl/sequence.hpp"

namespace coadm::rl {

torch::Device pick_device(const std::string& want);  // cpu | cuda | auto; UserError otherwise
void set_requires_grad(torch::nn::Module& m, bool on);
void copy_params(torch::nn::Module& dst, const torch::nn::Module& src);
// Sets the learning rate of every parameter group of an Adam optimizer.
void set_learning_rate(torch::optim::Adam& opt, double lr);

// One batch of S items as tensors, T = layout.frames() frames, rows S * n
// (agent-major inside each item: row s * n + i):
//   obs (T, S*n, od) and state (T, S, sd) normalized; act (T, S*n, A);
//   rew, alive (T, S, n); frame_ok, step_ok, term, team (T, S); h0 (S*n, H);
//   isw (1, S); ids (S*n) int64; expert (T, S*n, A) when the layout has it;
//   action_index (T, S*n) int64 when asked for: the row of the discrete table
//   (rl/discrete_actions.hpp) nearest each stored action.
struct StagedBatch {
  int64_t S = 0, n = 0, T = 0, B = 0, K = 0, od = 0, sd = 0, A = 0, H = 0;
  torch::Tensor obs, state, act, rew, alive, frame_ok, step_ok, term, team, h0, isw, ids, expert,
      action_index;
  // Loss-frame views: frames [B, B + K) ("current") and [B + 1, T) ("next").
  torch::Tensor mask() const { return step_ok.slice(0, B, B + K); }  // (K, S)
  torch::Tensor alive_now() const { return alive.slice(0, B, B + K); }
  torch::Tensor alive_next() const { return alive.slice(0, B + 1, T); }
  torch::Tensor not_terminal() const { return 1 - term.slice(0, B, B + K); }
  // Whether the frame after each loss frame has a decision of its own (K, S).
  torch::Tensor next_ok() const { return step_ok.slice(0, B + 1, T); }
  torch::Tensor state_now() const { return state.slice(0, B, B + K).reshape({K * S, sd}); }
  torch::Tensor state_next() const { return state.slice(0, B + 1, T).reshape({K * S, sd}); }
  // Per-UAV rewards of the loss frames times scale (K, S, n).
  torch::Tensor reward(double scale) const { return rew.slice(0, B, B + K) * scale; }
  // The swarm-level team reward of the loss frames times scale (K, S).
  torch::Tensor team_reward(double scale) const { return team.slice(0, B, B + K) * scale; }
  // The team reward r_tot of the loss frames (K, S): scale (sum_n r_n + team)
  // with team_sum, scale ((1/n) sum_n r_n + team) otherwise.
  torch::Tensor total_reward(double scale, bool team_sum) const {
    return reward(scale / (team_sum ? 1.0 : static_cast<double>(n))).sum(2) + team_reward(scale);
  }
  // What an independent learner's agent n is rewarded with (K, S, n): its own
  // reward plus the swarm-level team reward, times scale.
  torch::Tensor agent_reward(double scale) const { return reward(scale) + team_reward(scale).unsqueeze(2); }
  // Frames' keep flags per row (S*n, 1): padding frames keep the GRU state.
  torch::Tensor keep(int64_t t) const { return frame_ok[t].repeat_interleave(n).unsqueeze(1); }
};

class BatchStager {
 public:
  explicit BatchStager(const SequenceLayout& layout, torch::Device dev) : L_(layout), dev_(dev) {}
  StagedBatch stage(std::span<const float> items, std::span<const float> weights,
                    const RunningNormalizer& obs_norm, const RunningNormalizer& state_norm,
                    bool action_index = false);

 private:
  torch::Tensor tensor(std::vector<float>& v, std::vector<int64_t> shape);
  SequenceLayout L_;
  torch::Device dev_;
  std::vector<float> obs_, state_, act_, expert_, rew_, alive_, frame_ok_, step_ok_, term_, team_, h0_, isw_;
  std::vector<int64_t> index_;
};

// Unrolls a recurrent per-agent network over a staged batch: frames
// [0, burn_in) without gradients (warming the state from h0), then frames
// [burn_in, T) with gradients unless no_grad; returns the K + 1 outputs of
// the later frames stacked (K + 1, S*n, ...). step(obs_t, ids, h) returns
// (output, new hidden); padding frames keep the hidden state.
using UnrollStep = std::function<std::pair<torch::Tensor, torch::Tensor>(const torch::Tensor&, const torch::Tensor&,
                                                                         const torch::Tensor&)>;
torch::Tensor unroll(const StagedBatch& b, bool no_grad, const UnrollStep& step);

// n-step TD targets of the loss frames (K, S) or (K, S, n): for loss frame k,
//   y_k = sum_{i<m} gamma^i r[k+i] + gamma^m v[k+m-1]
// where v[j] is the value of the frame after loss frame j (frame B + j + 1)
// and the chain of rewards stops after m <= steps decisions: at a terminal
// decision (nothing bootstrapped), at an episode's last decision (its final
// frame bootstraps, as a time-out does in the one-step target) or at the
// window's last loss frame. not_term and next_ok are (K, S): 1 - terminal of
// loss frame j, and whether frame B + j + 1 has a decision of its own
// (step_ok). steps = 1 is the one-step target r + gamma not_term v.
// Intermediate entropy bonuses are not added (the rewards of the behaviour
// policy's decisions, as in n-step SAC practice); only the bootstrap is soft.
torch::Tensor n_step_targets(const torch::Tensor& r, const torch::Tensor& v, const torch::Tensor& not_term,
                             const torch::Tensor& next_ok, double gamma, int steps);

// Runs a on a second thread and b on this one, then rethrows the first
// failure of either: the two halves of an update whose graphs share no
// weights (grad mode is per thread, so each half sets its own).
void side_by_side(const std::function<void()>& a, const std::function<void()>& b);

// A learner's checkpoint: a shape tensor (checked first, with its names for
// the message), the algorithm, modules, optimizers and loose tensors (copied
// in place on load, the same element count), the update counters. The
// Learner base class saves, loads and checksums what archive() returns.
struct ArchiveParts {
  std::string algo;
  torch::Device device{torch::kCPU};  // where the state lives (load maps onto it)
  torch::Tensor shape;
  std::string shape_names;  // e.g. "(obs, state, agents, hidden)"
  std::vector<std::pair<std::string, torch::nn::Module*>> modules;
  std::vector<std::pair<std::string, torch::optim::Optimizer*>> optimizers;
  std::vector<std::pair<std::string, torch::Tensor*>> tensors;
};
std::string save_archive(const ArchiveParts& parts, uint64_t updates, uint64_t skipped);
// Throws UserError naming origin when the bytes were written by another
// algorithm or do not fit this shape.
void load_archive(const std::string& bytes, const std::string& origin, const ArchiveParts& parts,
                  uint64_t& updates, uint64_t& skipped);
// A checksum over the modules' parameters and the loose tensors (tests).
double archive_checksum(const ArchiveParts& parts);

}  // namespace coadm::rl
