#include "eval/jobs.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.hpp"
#include "core/files.hpp"
#include "core/process.hpp"
#include "core/progress.hpp"

namespace coadm::eval {

namespace fs = std::filesystem;

namespace {

double number(const std::string& s) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    return used == s.size() && std::isfinite(v) ? v : 0.0;
  } catch (const std::exception&) {
    return 0.0;
  }
}

// The last row of a run's train_log.csv: (wall_s, env_steps), zeros if none
// yet. Reads only the file's tail (the log grows for the whole run).
std::pair<double, double> last_log_row(const fs::path& log) {
  std::ifstream in(log, std::ios::binary | std::ios::ate);
  if (!in) return {0.0, 0.0};
  const std::streamoff size = in.tellg(), back = std::min<std::streamoff>(size, 4096);
  in.seekg(size - back);
  std::string tail(static_cast<size_t>(back), '\0');
  in.read(tail.data(), back);
  while (!tail.empty() && tail.back() == '\n') tail.pop_back();
  const auto cells = split_fields(tail.substr(tail.find_last_of('\n') + 1));
  if (cells.size() < 2) return {0.0, 0.0};
  const double w = number(cells[0]), st = number(cells[1]);
  return {w, st};
}

// A run in its own process group (the terminal's Ctrl-C reaches the
// experiment, which passes it on once) that ends with the experiment.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  ChildOptions o;
  o.output = log.string();
  o.own_group = true;
  o.die_with_parent = true;
  return spawn_child(args, o);
}

std::string tail_of(const fs::path& log, int lines) {
  std::ifstream in(log);
  std::vector<std::string> all;
  std::string line;
  while (std::getline(in, line)) all.push_back(line);
  std::string out;
  for (size_t i = all.size() > static_cast<size_t>(lines) ? all.size() - lines : 0; i < all.size(); ++i) {
    out += "  " + all[i] + "\n";
  }
  return out;
}

}  // namespace

void claim_experiment_dir(const std::string& out, const std::string& plan_json) {
  ensure_directory(out);
  const fs::path ident = fs::path(out) / "experiment.json";
  if (fs::exists(ident)) {
    const nlohmann::json old = nlohmann::json::parse(read_file(ident), nullptr, false);
    if (old.is_discarded() || old != nlohmann::json::parse(plan_json)) {
      throw UserError(fmt::format("{} holds an experiment of another plan ({}); use another --out", out,
                                  ident.string()));
    }
  } else {
    write_text_atomic(ident, plan_json + "\n");
  }
}

void run_train_jobs(const std::vector<TrainJob>& jobs, int parallel, double budget, bool by_time,
                    const std::string& label, bool progress, Progress* shared) {
  std::vector<const TrainJob*> pending;
  int finished = 0;
  for (const TrainJob& j : jobs) {
    if (fs::exists(fs::path(j.dir) / "done")) {
      ++finished;
    } else {
      pending.push_back(&j);
    }
  }
  if (finished > 0) spdlog::info("{}: {} of {} runs finished already", label, finished, jobs.size());
  // The line counts the runs this call trains: runs finished by an earlier
  // call would count as instant work and make the rate and ETA a lie.
  const int finished_before = finished;
  const auto total = static_cast<uint64_t>(budget * static_cast<double>(pending.size()));
  const std::string unit = by_time ? "run-s" : "decisions";
  std::unique_ptr<Progress> own;
  Progress* bar = nullptr;
  if (shared) {
    shared->restart(label, total, unit);
    bar = shared;
  } else if (progress && !pending.empty()) {  // nothing left to train: no line
    own = std::make_unique<Progress>(label, total, unit);
    bar = own.get();
  }
  std::map<pid_t, const TrainJob*> running;
  std::string failure;
  // Ctrl-C or SIGTERM: every running run is asked once to stop (it saves its
  // checkpoint and exits 130), the experiment waits for them and stops too.
  const StopSignals stop;
  bool stopping = false;
  size_t next = 0;
  auto next_draw = std::chrono::steady_clock::now();
  // After a failure no run starts; the loop ends when the running ones have.
  while ((failure.empty() && !stopping && next < pending.size()) || !running.empty()) {
    if (stop.requested() && !stopping) {
      stopping = true;
      for (const auto& [pid, j] : running) ::kill(pid, SIGINT);
      spdlog::warn("{}: stopping; {} running runs are saving their checkpoints (a second Ctrl-C ends at once)",
                   label, running.size());
    }
    // Start runs up to `parallel` (none after a failure or a stop).
    while (failure.empty() && !stopping && next < pending.size() &&
           static_cast<int>(running.size()) < parallel) {
      const TrainJob& j = *pending[next++];
      const fs::path dir(j.dir);
      ensure_directory(dir.parent_path());
      const bool resume = fs::exists(dir / "checkpoint.bin");
      if (!resume) fs::remove_all(dir);  // a start that never checkpointed
      std::vector<std::string> args = j.args;
      args.push_back("--save-replay");
      if (resume) args.push_back("--resume");
      const fs::path log = dir.string() + ".log";
      {
        std::ofstream(log, std::ios::app) << "$ " << fmt::format("{}", fmt::join(args, " ")) << "\n";
      }
      running[spawn(args, log)] = &j;
    }
    // Collect finished children.
    pid_t pid = -1;
    ExitStatus status;
    for (const auto& [p, j] : running) {
      if (const auto s = poll_child(p)) {
        pid = p;
        status = *s;
        break;
      }
    }
    if (pid > 0) {
      const TrainJob& j = *running[pid];
      running.erase(pid);
      if (status.ok()) {
        write_text_atomic(fs::path(j.dir) / "done", "ok\n");
        std::error_code ec;  // the pools of a run nobody resumes; a failure to remove them loses nothing
        fs::remove(fs::path(j.dir) / "checkpoint.bin", ec);
        ++finished;
      } else if (failure.empty() && !(stopping && status.exited && status.code == 130)) {
        const bool interrupted = status.exited && status.code == 130;  // its checkpoint saved
        failure = fmt::format("{} {} ({}); its log {}.log ends:\n{}", j.label,
                              interrupted ? "was interrupted (run the experiment again to resume it)" : "failed",
                              status.describe(), j.dir, tail_of(j.dir + ".log", 8));
      }
      continue;
    }
    if (bar && std::chrono::steady_clock::now() >= next_draw) {
      next_draw = std::chrono::steady_clock::now() + std::chrono::seconds(2);
      double done = budget * (finished - finished_before);
      for (const auto& [p, j] : running) {
        const auto [wall, steps] = last_log_row(fs::path(j->dir) / "train_log.csv");
        done += std::min(budget, by_time ? wall : steps);
      }
      bar->update(static_cast<uint64_t>(done),
                  fmt::format("{}/{} runs done, {} running", finished, jobs.size(), running.size()));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  if (own) own->finish(fmt::format("{} runs", jobs.size()));
  if (!failure.empty()) throw UserError(failure);
  if (stopping) {
    throw Interrupted(fmt::format("{}: stopped by signal {} with {} of {} runs finished; the stopped runs saved "
                                  "their checkpoints: run the same command again to resume",
                                  label, stop.signal(), finished, jobs.size()));
  }
}

}  // namespace coadm::eval
