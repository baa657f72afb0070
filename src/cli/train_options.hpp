// The options of a training job, shared by `coadm train` (one process) and
// `coadm cloud` (the learner of a distributed run): the same flags build the
// same edgecloud::TrainRun.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "edgecloud/trainer.hpp"

namespace coadm::cli {

struct TrainOptions {
  std::string config, algo, uav, scenario, preset = "paper", out, device;
  bool resume = false, no_plots = false, quiet = false, save_replay = false;
  int obstacles = -1, envs = 0;
  int64_t eval_every = -1;
  double minutes = -1;
  int64_t steps = 0;
  int pool = 0;  // --pool: both pools' capacity [world decisions], 0: the config's
  uint64_t seed = 0;
  bool seed_set = false;
  std::vector<std::string> ablate;
};

// Registers every training flag (--config, --algo, --uav, --scenario, --preset,
// --out, --resume, --device, --minutes, --steps, --pool, --obstacles, --envs, --seed,
// --eval-every, --ablate, --save-replay, --no-plots, --quiet) on cmd.
void add_train_options(CLI::App* cmd, const std::shared_ptr<TrainOptions>& o);
// The run those flags describe (config loaded and overridden, world resolved,
// expert planner from the evaluation registry); `command` starts run.json's
// description. default_out is used when --out is not given (empty: the
// config's name and preset under runs/).
edgecloud::TrainRun make_train_run(const TrainOptions& o, const std::string& command,
                            const std::string& default_out = "");
// The config file the options name (--config, or the algorithm's default).
std::string train_config_path(const TrainOptions& o);

}  // namespace coadm::cli
