// Training runs of an experiment as `coadm train` child processes
// (ablation, paper): each in its own directory with its log beside it
// (DIR.log), `parallel` at a time, one progress line over all of them.
// Resumable: a finished run (DIR/done) is kept, an interrupted one resumes
// from its checkpoint (--resume is added), a start that never checkpointed
// starts over. Every run trains with --save-replay, so its checkpoint holds
// its experience pools and a resumed run goes on with the pools it had (not
// with empty ones); a finished run is never resumed, so its checkpoint (the
// pools: about 2 GB for two 200,000-decision pools) is removed when it is
// marked done. Each run has its own process group and gets SIGTERM if the
// experiment dies; Ctrl-C or SIGTERM to the experiment is passed on to the
// running runs once (they save their checkpoints), and run_train_jobs throws
// Interrupted when they have stopped.
#pragma once

#include <string>
#include <vector>

namespace coadm {
class Progress;
}

namespace coadm::eval {

// An experiment's directory: OUT/experiment.json records its plan (JSON
// text); a directory holding another plan is refused (UserError), a new one
// gets the record.
void claim_experiment_dir(const std::string& out, const std::string& plan_json);

struct TrainJob {
  std::string label;              // for messages, e.g. "run full seed 2"
  std::vector<std::string> args;  // the command line (binary first), without --resume and --save-replay
  std::string dir;                // its --out
};

// Runs the jobs not finished yet. budget: each run's budget in wall seconds
// (by_time) or world decisions, for the progress line (read from the runs'
// train_log.csv). Throws UserError naming the first failed run and the tail
// of its log (no new run starts after a failure; the running ones finish).
// shared: draw on this progress line (restarted with label; the caller
// finishes it) instead of one of its own.
void run_train_jobs(const std::vector<TrainJob>& jobs, int parallel, double budget, bool by_time,
                    const std::string& label, bool progress, Progress* shared = nullptr);

}  // namespace coadm::eval
