// A training run's checkpoint (checkpoint.bin in its folder): what `coadm
// train --resume` and a restarted `coadm cloud` continue from. One bundle
// (rl/bundle.hpp) with the sections
//   meta        format, the replay items' shape and airframe (checked at load:
//               a run cannot resume another run's networks), the run's
//               counters, both normalizers, the prediction network's shape
//               and the transport's ingestion state (what it had handed over)
//   learner     networks, optimizers and temperatures (Learner::save)
//   predictor   the prediction network and its optimizer (when on)
//   replay      the experience pool (with save_replay)
//   actor_ema   the averaged actor weights (with actor_ema > 0), float32
// written to a temporary and renamed, so a run killed while writing keeps its
// last complete checkpoint. Torch-free header.
#pragma once

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rl/sequence.hpp"

namespace coadm::rl {
class DualReplay;
class Learner;
class RunningNormalizer;
namespace predict {
class OnlinePredictor;
}
}  // namespace coadm::rl

namespace coadm::edgecloud {

// A run's counters, kept across its sessions.
struct RunCounters {
  int64_t env_steps = 0, episodes = 0, collected = 0, sampled = 0, uav_decisions = 0;
  int64_t next_eval = 0, evals = 0;
  double wall_s = 0;  // wall time of its sessions so far
  // The best validation evaluation so far (success, then return): actor_best.pt.
  double best_success = -1, best_return = -1e300;
};

// The parts of a run a checkpoint holds, by reference: save reads them, load
// writes them. Null or empty parts are left out (replay: not saved; ema: no
// weight average).
struct CheckpointParts {
  rl::SequenceLayout layout;
  std::string airframe;
  RunCounters counters;
  rl::RunningNormalizer* obs_norm = nullptr;
  rl::RunningNormalizer* state_norm = nullptr;
  rl::Learner* learner = nullptr;
  rl::predict::OnlinePredictor* predictor = nullptr;
  rl::DualReplay* replay = nullptr;
  std::vector<float>* actor_ema = nullptr;
  nlohmann::json* transport = nullptr;  // ExperienceSource::ingestion_state
};

void save_checkpoint(const std::filesystem::path& file, const CheckpointParts& parts);

// Loads file into parts and returns the run's counters. Throws UserError when
// the file is not a checkpoint, is damaged, or belongs to a run of another
// shape (airframe, sensors, swarm size, network or predictor settings). The
// pool loads when the file holds one and parts.replay is set; the weight
// average when both have one (a run that turns it on at a resume starts it
// from the live weights: *actor_ema is left empty).
RunCounters load_checkpoint(const std::filesystem::path& file, CheckpointParts& parts);

}  // namespace coadm::edgecloud
