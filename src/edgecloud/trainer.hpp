// `coadm train`: the whole training job in one process. The collector (edge
// role) runs on its own thread with the in-process transport; the learner
// (cloud role) owns the dual replay, the normalizers and the networks on the
// calling thread. Torch-free header.
//
// Run directory (--out):
//   run.json          the configuration of the run (echo)
//   train_log.csv     one row every log_every_s: rates, episode statistics,
//                     losses, temperature, replay sizes
//   eval.csv          one row per evaluation (deterministic actor, fixed
//                     validation seeds 1000001..): success, crashes, return and
//                     every aggregated metric of metrics::metric_fields() over
//                     the successful episodes (as the harness reports them)
//   checkpoint.bin    (edgecloud/checkpoint.hpp) networks, optimizers,
//                     temperatures, normalizers,
//                     counters and, with save_replay, the experience pool
//                     (atomic write, every checkpoint_every_s and at the end)
//   edges.csv         one row per collecting edge every log_every_s: its
//                     world decisions and rate, messages, policy lag
//                     (updates since the actor it flew), staleness (seconds
//                     since its last message) and buffer drops ("local" is the
//                     in-process collector)
//   actor.pt          the exported actor (rl/actor_model.hpp), loadable by
//                     `coadm eval --method coadm --policy` and the onboard module
//   learning_curves.png
// --resume continues from checkpoint.bin; logs are cut back to the
// checkpoint so no row is counted twice. Ctrl-C stops cleanly (checkpoint,
// export, plots).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "metrics/metrics.hpp"
#include "rl/actor_model.hpp"
#include "rl/sequence.hpp"
#include "rl/train_config.hpp"
#include "sim/config.hpp"

namespace coadm::edgecloud {

// The learning types the roles carry.
using rl::ActorModel;
using rl::SequenceLayout;
using rl::TrainConfig;

class ExperienceSource;
class PolicyPublisher;

struct TrainRun {
  TrainConfig cfg;
  sim::WorldConfig world;
  std::string out_dir;
  bool resume = false;
  bool progress = true;   // progress line on stderr
  bool plots = true;      // learning_curves.png at the end
  std::string description;  // echoed in run.json
  // Builds the expert planner named by cfg.expert (one per collecting world);
  // required when cfg.expert is not "none" (the CLI takes it from the
  // evaluation registry, so rl does not depend on the planners).
  std::function<std::unique_ptr<sim::Policy>()> make_expert;
  // The cloud role of a distributed run (coadm cloud): experience comes from
  // `source`, actors go to `publisher` (the Redis transport, edgecloud/), and no
  // collector runs in this process; the source's commit() follows every
  // checkpoint, and the last actor is published as final. Both null: the
  // in-process collector and transport.
  ExperienceSource* source = nullptr;
  PolicyPublisher* publisher = nullptr;
};

struct EvalResult {
  int64_t env_steps = 0;
  double wall_s = 0;
  int episodes = 0;
  double success_rate = 0;    // whole swarm at the goal
  double uav_done_rate = 0;   // UAVs at their goal / all UAVs
  double crash_rate = 0;      // crashed UAVs / all UAVs
  double return_mean = 0;     // mean over UAVs and episodes of the summed reward
  // Rates, crashes and the quality metrics (metrics::aggregate:
  // CT, extra distance, curvature, VSSIM, ... over the successful episodes
  // only, n = successes), so that a swarm that crashes early cannot look good.
  metrics::AggregateMetrics metrics;
};

struct TrainSummary {
  int64_t env_steps = 0, episodes = 0, updates = 0, skipped = 0;
  double wall_s = 0;
  std::vector<EvalResult> evals;
  // The weight-averaged actor's evaluations on the same episodes (actor_ema > 0).
  std::vector<EvalResult> ema_evals;
  std::string actor_path, checkpoint_path;
  std::string ema_actor_path;  // actor_ema.pt, when actor_ema > 0
  // Stopped by the interrupt flag before a budget ran out: its actor and
  // checkpoint are written, the run is not finished (resume it).
  bool interrupted = false;
};

TrainSummary train(const TrainRun& run, const std::atomic<bool>* interrupt = nullptr);

// The replay items of a run (the learner's and every collector's layout).
SequenceLayout sequence_layout(const TrainConfig& cfg, const sim::WorldConfig& world);

// Deterministic evaluation of an actor on scenario seeds seed0 .. seed0 + episodes - 1.
EvalResult evaluate_actor(const ActorModel& model, const sim::WorldConfig& world, int episodes,
                          uint64_t seed0);

}  // namespace coadm::edgecloud
