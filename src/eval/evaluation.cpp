#include "eval/evaluation.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <tuple>

#include "core/error.hpp"
#include "core/csv_table.hpp"
#include "core/files.hpp"
#include "core/hash.hpp"
#include "core/progress.hpp"
#include "core/thread_pool.hpp"
#include "eval/registry.hpp"
#include "sim/rollout.hpp"
#include "sim/trajectory.hpp"

namespace coadm::eval {

namespace fs = std::filesystem;

namespace {

// episodes.csv: one table for the header, the writer and the reader.
const CsvTable<EpisodeRow>& episodes_table() {
  static const CsvTable<EpisodeRow> t = [] {
    CsvTable<EpisodeRow> t;
    t.field("method", [](EpisodeRow& r) -> auto& { return r.method; })
        .field("airframe", [](EpisodeRow& r) -> auto& { return r.airframe; })
        .field("obstacles", [](EpisodeRow& r) -> auto& { return r.obstacles; })
        .field("episode", [](EpisodeRow& r) -> auto& { return r.episode; })
        .field("scenario_seed", [](EpisodeRow& r) -> auto& { return r.scenario_seed; })
        .field("end", [](EpisodeRow& r) -> auto& { return r.m.end; })
        .field("success", [](EpisodeRow& r) -> auto& { return r.m.success; })
        .field("uavs_done", [](EpisodeRow& r) -> auto& { return r.m.uavs_done; })
        .field("uavs_crashed", [](EpisodeRow& r) -> auto& { return r.m.uavs_crashed; })
        .field("uavs_timed_out", [](EpisodeRow& r) -> auto& { return r.m.uavs_timed_out; });
    for (const std::string& cause : sim::crash_cause_names()) {
      CsvColumn<EpisodeRow> c;
      c.key = "crash_" + cause;
      c.write = [cause](const EpisodeRow& r) {
        const auto it = r.m.crashes.find(cause);
        return std::to_string(it == r.m.crashes.end() ? 0 : it->second);
      };
      c.read = [cause](EpisodeRow& r, const std::string& v) {
        size_t used = 0;
        r.m.crashes[cause] = std::stoi(v, &used);
        if (used != v.size()) throw std::invalid_argument("not an integer: " + v);
      };
      t.add(std::move(c));
    }
    for (const metrics::MetricField& f : metrics::metric_fields()) {
      t.field(f.key, [f](EpisodeRow& r) -> double& { return r.m.*f.value; });
    }
    t.field("decision_us_per_uav", [](EpisodeRow& r) -> auto& { return r.decision_us_per_uav; })
        .field("wall_s", [](EpisodeRow& r) -> auto& { return r.wall_s; });
    return t;
  }();
  return t;
}

using Key = std::tuple<std::string, std::string, int, int>;
Key key_of(const EpisodeRow& r) { return {r.method, r.airframe, r.obstacles, r.episode}; }

}  // namespace

std::string episodes_csv_header() { return episodes_table().header(); }

std::string to_csv(const EpisodeRow& r) { return episodes_table().row(r); }

std::vector<EpisodeRow> read_episodes_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UserError("cannot read " + path);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  std::vector<EpisodeRow> rows;
  size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // incomplete last line: an interrupted write
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line_no;
    if (line_no == 1) {
      if (line != episodes_csv_header()) {
        throw UserError(path + ": not an episodes.csv of this version (header differs); use "
                               "another --out directory");
      }
      continue;
    }
    try {
      EpisodeRow r = episodes_table().parse(split_fields(line));
      r.m.n_uav = r.m.uavs_done + r.m.uavs_crashed + r.m.uavs_timed_out;
      rows.push_back(std::move(r));
    } catch (const std::logic_error& e) {
      throw UserError(fmt::format("{}:{}: malformed row ({})", path, line_no, e.what()));
    }
  }
  return rows;
}

std::string policy_for(const EvalSpec& s, const std::string& method, const std::string& airframe) {
  if (auto p = s.policies.find(method + "@" + airframe); p != s.policies.end()) return p->second;
  if (auto p = s.policies.find(method); p != s.policies.end()) return p->second;
  return s.policy_file;
}

void validate_spec(const EvalSpec& s) {
  if (s.methods.empty()) throw UserError("--method: give at least one method");
  if (s.airframes.empty()) throw UserError("--uav: give at least one airframe");
  if (s.obstacles.empty()) throw UserError("--obstacles: the obstacle list is empty");
  if (s.episodes < 1) throw UserError("--episodes must be at least 1");
  std::set<std::string> seen;
  for (const auto& m : s.methods) {
    if (!seen.insert(m).second) throw UserError("--method lists '" + m + "' twice");
    methods().find(m);  // throws for unknown methods
  }
  for (const auto& [m, f] : s.params) {
    if (!seen.count(m)) throw UserError("--params given for '" + m + "', which is not evaluated");
  }
  for (const auto& [key, f] : s.policies) {
    const std::string m = key.substr(0, key.find('@'));
    if (!seen.count(m)) throw UserError("--policy given for '" + key + "', which is not evaluated");
    if (key.find('@') != std::string::npos) {
      const std::string a = key.substr(key.find('@') + 1);
      if (std::find(s.airframes.begin(), s.airframes.end(), a) == s.airframes.end()) {
        throw UserError("--policy given for '" + key + "': airframe " + a + " is not evaluated");
      }
    }
  }
  for (const auto& a : s.airframes) {
    for (int n : s.obstacles) {
      if (n < 0) throw UserError(fmt::format("--obstacles: negative count {}", n));
      const sim::WorldConfig c = sim::resolve_world_config(a, s.scenario, n);
      sim::generate_scenario(c, s.seed);  // obstacles placeable at all
      // Every method builds for this airframe and accepts its world (files
      // readable, parameters valid, a learned actor of the right airframe and
      // observation size) before anything runs.
      const sim::World w(c, s.seed);
      for (const auto& m : s.methods) {
        MethodArgs args;
        args.airframe = c.airframe.type;
        args.policy_file = policy_for(s, m, a);
        if (auto p = s.params.find(m); p != s.params.end()) args.params_file = p->second;
        methods().make(m, args)->configure(w.policy_spec());
      }
    }
  }
}

namespace {

// What the rows of an output directory depend on beyond their keys: the
// scenario, the first seed and the content of every policy and parameter
// file. Resuming a directory whose rows came from anything else would mix two
// experiments in one report.
std::string run_identity(const EvalSpec& s) {
  auto content = [](const std::string& file) {
    return file.empty() ? std::string("none") : fmt::format("{:016x}", fnv1a(read_file(file)));
  };
  std::string id = fmt::format("scenario: {}\nseed: {}\npolicy: {}\n", s.scenario, s.seed,
                               content(s.policy_file));
  for (const auto& [key, file] : s.policies) id += fmt::format("policy {}: {}\n", key, content(file));
  for (const auto& [method, file] : s.params) id += fmt::format("params {}: {}\n", method, content(file));
  return id;
}

EpisodeRow run_episode(const EvalSpec& s, const std::string& method, const std::string& airframe,
                       int obstacles, int episode) {
  const auto t0 = std::chrono::steady_clock::now();
  const sim::WorldConfig c = sim::resolve_world_config(airframe, s.scenario, obstacles);
  const uint64_t scenario_seed = s.seed + static_cast<uint64_t>(episode);
  sim::World w(c, scenario_seed);
  sim::TrajectoryRecorder rec;
  w.set_observer(&rec);
  w.reset(scenario_seed);
  MethodArgs a;
  a.airframe = c.airframe.type;
  a.policy_file = policy_for(s, method, airframe);
  if (auto p = s.params.find(method); p != s.params.end()) a.params_file = p->second;
  auto policy = methods().make(method, a);
  policy->configure(w.policy_spec());
  const sim::RolloutStats st = sim::rollout(w, *policy);
  const sim::Trajectory traj = rec.trajectory(w);
  EpisodeRow r;
  r.method = method;
  r.airframe = airframe;
  r.obstacles = obstacles;
  r.episode = episode;
  r.scenario_seed = scenario_seed;
  r.m = metrics::compute_episode(traj);
  r.decision_us_per_uav = st.uav_decisions ? 1e6 * st.policy_seconds / st.uav_decisions : 0.0;
  if (s.save_trajectories) {
    const fs::path dir = fs::path(s.out) / "trajectories";
    sim::write_trajectory(
        (dir / fmt::format("{}_{}_{}_{:03d}.ctraj", method, airframe, obstacles, episode)).string(),
        traj);
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace

EvalSummary run_evaluation(const EvalSpec& s) {
  validate_spec(s);
  ensure_directory(s.out);
  if (s.save_trajectories) ensure_directory(fs::path(s.out) / "trajectories");
  const fs::path csv = fs::path(s.out) / "episodes.csv";

  // Resume: keep the complete rows of an earlier run, drop a torn last line.
  // Only rows of the same run (scenario, seed, policy and parameter files).
  const fs::path id_file = fs::path(s.out) / "run_identity.txt";
  const std::string id = run_identity(s);
  std::vector<EpisodeRow> rows;
  if (fs::exists(csv)) {
    rows = read_episodes_csv(csv.string());
    const std::string earlier = fs::exists(id_file) ? read_file(id_file) : std::string();
    if (!rows.empty() && earlier != id) {
      throw UserError(fmt::format(
          "{} holds episodes of another run ({}); use another --out or delete it.\nthis run:\n{}",
          s.out, earlier.empty() ? "no run_identity.txt beside them" : "its run_identity.txt:\n" + earlier,
          id));
    }
    std::string text = episodes_csv_header() + "\n";
    for (const auto& r : rows) text += to_csv(r) + "\n";
    write_text_atomic(csv, text);
  } else {
    write_text_atomic(csv, episodes_csv_header() + "\n");
  }
  write_text_atomic(id_file, id);
  std::set<Key> done;
  for (const auto& r : rows) done.insert(key_of(r));

  struct Job {
    std::string method, airframe;
    int obstacles, episode;
  };
  std::vector<Job> jobs;
  int total = 0;
  for (const auto& a : s.airframes) {
    for (int n : s.obstacles) {
      for (int e = 0; e < s.episodes; ++e) {
        for (const auto& m : s.methods) {
          ++total;
          if (!done.count(Key{m, a, n, e})) jobs.push_back({m, a, n, e});
        }
      }
    }
  }
  EvalSummary summary;
  summary.total = total;
  summary.resumed = total - static_cast<int>(jobs.size());
  if (summary.resumed > 0) {
    spdlog::info("eval: resuming, {} of {} episodes already in {}", summary.resumed, total, csv.string());
  }

  std::FILE* out = std::fopen(csv.c_str(), "ab");
  if (!out) throw UserError("cannot append to " + csv.string());
  std::mutex mu;
  std::optional<Progress> own;
  if (s.progress) {
    s.progress->restart(s.progress_label, static_cast<uint64_t>(jobs.size()), "episodes");
  } else {
    own.emplace(s.progress_label, static_cast<uint64_t>(jobs.size()), "episodes");
  }
  Progress& progress = s.progress ? *s.progress : *own;
  int finished = 0, successes = 0;
  ThreadPool pool(std::max(1, s.threads));
  try {
    pool.parallel_for(jobs.size(), [&](size_t j) {
      const Job& job = jobs[j];
      EpisodeRow r = run_episode(s, job.method, job.airframe, job.obstacles, job.episode);
      const std::string line = to_csv(r) + "\n";
      std::lock_guard<std::mutex> lock(mu);
      // One write per complete row, flushed: an interruption loses at most
      // the row being written, which the resume drops.
      std::fwrite(line.data(), 1, line.size(), out);
      std::fflush(out);
      rows.push_back(std::move(r));
      ++finished;
      successes += rows.back().m.success;
      progress.update(static_cast<uint64_t>(finished),
                      fmt::format("last {} {} n={} ep {}: {}", job.method, job.airframe,
                                  job.obstacles, job.episode, rows.back().m.end));
    });
  } catch (...) {
    std::fclose(out);
    throw;
  }
  std::fclose(out);
  if (own) own->finish(fmt::format("{}/{} successful", successes, finished));
  summary.ran = finished;
  write_reports(s, rows);
  summary.report = (fs::path(s.out) / "report.md").string();
  return summary;
}

}  // namespace coadm::eval
