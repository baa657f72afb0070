// coadm fly: flies a swarm in which every UAV decides onboard. Each UAV has
// its own onboard module instance (include/coadm/onboard.h, used through its
// C interface only, as a flight computer would) fed with that UAV's own
// local observation; prints every episode's outcome, the paper's metrics
// over the episodes (as `coadm eval` aggregates them) and the measured
// onboard decision latency.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "cli/commands.hpp"
#include "coadm/onboard.h"
#include "core/error.hpp"
#include "core/files.hpp"
#include "core/format.hpp"
#include "eval/evaluation.hpp"
#include "metrics/metrics.hpp"
#include "rl/predict/graph.hpp"
#include "sim/trajectory.hpp"
#include "sim/world.hpp"

namespace coadm::cli {

namespace {

struct FlyOptions {
  WorldOptions world;
  std::string policy;
  uint64_t seed = 1;
  int episodes = 1;
  std::string out;  // empty: write nothing
};

// One UAV's flight computer: its own module instance, its recurrent state
// and, for an actor that reads the prediction network's embedding, the
// graph frames it builds from its own view (rl/predict/graph.hpp).
class OnboardUav {
 public:
  OnboardUav(const std::string& path, int id) : id_(id) {
    char err[1024];
    coadm_onboard* m = nullptr;
    if (coadm_onboard_open(path.c_str(), &m, err, sizeof err) != COADM_ONBOARD_OK) {
      throw UserError(std::string("--policy: ") + err);
    }
    module_.reset(m);
    check(coadm_onboard_get_info(m, &info_));
    state_.resize(static_cast<size_t>(info_.state_size));
    if (info_.embedding_dim > 0) {
      rl::predict::GraphScale scale;
      scale.position_m = info_.graph_position_m;
      scale.speed_mps = info_.graph_speed_mps;
      scale.accel_mps2 = info_.graph_accel_mps2;
      scale.rate_rps = info_.graph_rate_rps;
      scale.edge_range_m = info_.graph_edge_range_m;
      scale.decision_dt_s = info_.graph_decision_dt_s;
      graph_.emplace(
          rl::predict::GraphShape{info_.graph_uavs, info_.graph_obstacles, info_.graph_window},
          scale);
    }
  }
  OnboardUav(const OnboardUav&) = delete;
  OnboardUav& operator=(const OnboardUav&) = delete;

  const coadm_onboard_info& info() const { return info_; }

  void reset() {
    check(coadm_onboard_reset(module_.get(), state_.data(), state_.size()));
    if (graph_) graph_->reset();
  }

  // One decision from the UAV's own observation; returns the time the
  // module took [s] (the graph frame is the UAV's sensing, not timed).
  double decide(const sim::Observation& obs, std::span<float> action) {
    if (graph_) {
      graph_->build(obs.view, frame_);
      const coadm_onboard_graph_frame f{frame_.x.data(),   frame_.x.size(),    frame_.adj.data(),
                                        frame_.adj.size(), frame_.mask.data(), frame_.mask.size()};
      const auto t0 = std::chrono::steady_clock::now();
      const int rc = coadm_onboard_decide_graph(module_.get(), id_, obs.features.data(),
                                                obs.features.size(), &f, state_.data(),
                                                state_.size(), action.data(), action.size());
      const auto t1 = std::chrono::steady_clock::now();
      check(rc);
      return std::chrono::duration<double>(t1 - t0).count();
    }
    const auto t0 = std::chrono::steady_clock::now();
    const int rc =
        coadm_onboard_decide(module_.get(), id_, obs.features.data(), obs.features.size(),
                             state_.data(), state_.size(), action.data(), action.size());
    const auto t1 = std::chrono::steady_clock::now();
    check(rc);
    return std::chrono::duration<double>(t1 - t0).count();
  }

 private:
  void check(int rc) const {
    COADM_CHECK(rc == COADM_ONBOARD_OK, fmt::format("onboard module of UAV {}: {} ({})", id_,
                                                    coadm_onboard_last_error(module_.get()),
                                                    coadm_onboard_status_name(rc)));
  }

  int id_;
  std::unique_ptr<coadm_onboard, decltype(&coadm_onboard_close)> module_{nullptr,
                                                                         &coadm_onboard_close};
  coadm_onboard_info info_{};
  std::vector<float> state_;
  std::optional<rl::predict::GraphBuilder> graph_;
  rl::predict::GraphFrame frame_;
};

// The actor must fly this world: its airframe, its observation layout, ids
// for every UAV.
void check_actor_fits(const coadm_onboard_info& a, const std::string& path, const sim::World& w) {
  const std::string airframe = sim::to_string(w.config().airframe.type);
  if (airframe != a.airframe) {
    throw UserError(
        fmt::format("--policy {}: the actor was trained for the {}, this world flies the {} "
                    "(--uav)",
                    path, a.airframe, airframe));
  }
  if (a.obs_dim != w.layout().size) {
    throw UserError(
        fmt::format("--policy {}: the actor reads observations of {} floats, this world "
                    "gives {} (other sensor or neighbour settings)",
                    path, a.obs_dim, w.layout().size));
  }
  if (w.n_uav() > a.n_agents) {
    throw UserError(
        fmt::format("--policy {}: the actor knows {} agent ids, this world flies {} UAVs", path,
                    a.n_agents, w.n_uav()));
  }
}

struct Latency {
  double mean_us = 0, p50_us = 0, p99_us = 0, max_us = 0;
  size_t decisions = 0;
};

Latency latency_of(std::vector<double> seconds) {
  Latency l;
  l.decisions = seconds.size();
  if (seconds.empty()) return l;
  std::sort(seconds.begin(), seconds.end());
  double sum = 0;
  for (double s : seconds) sum += s;
  auto quantile = [&](double q) {
    const size_t k = static_cast<size_t>(std::ceil(q * static_cast<double>(seconds.size())));
    return 1e6 * seconds[std::clamp<size_t>(k, 1, seconds.size()) - 1];
  };
  l.mean_us = 1e6 * sum / static_cast<double>(seconds.size());
  l.p50_us = quantile(0.50);
  l.p99_us = quantile(0.99);
  l.max_us = 1e6 * seconds.back();
  return l;
}

nlohmann::json to_json(const Latency& l) {
  return {{"mean_us", l.mean_us},
          {"p50_us", l.p50_us},
          {"p99_us", l.p99_us},
          {"max_us", l.max_us},
          {"decisions", l.decisions}};
}


void run_fly(const FlyOptions& o) {
  // Everything is checked before anything is written.
  const sim::WorldConfig cfg = o.world.resolve();
  sim::World world(cfg, o.seed);
  const int n = world.n_uav();
  std::vector<std::unique_ptr<OnboardUav>> uavs;
  for (int i = 0; i < n; ++i) {
    uavs.push_back(std::make_unique<OnboardUav>(o.policy, i));
    check_actor_fits(uavs.back()->info(), o.policy, world);
  }
  const coadm_onboard_info& info = uavs.front()->info();
  if (!o.out.empty()) ensure_directory(o.out);
  spdlog::info(
      "fly: {} x {} in {} ({} obstacles), {} actor {} with one onboard module per UAV{}, seed "
      "{}, {} episode(s)",
      n, sim::to_string(cfg.airframe.type), sim::to_string(cfg.scenario.type),
      cfg.scenario.obstacles, info.algo, o.policy,
      info.embedding_dim > 0 ? " (graph frames + predictor embedding)" : "", o.seed, o.episodes);

  sim::TrajectoryRecorder recorder;
  world.set_observer(&recorder);
  std::vector<float> actions(static_cast<size_t>(n * sim::kActionDim));
  std::vector<std::vector<double>> seconds(static_cast<size_t>(n));  // per UAV, every decision
  std::vector<metrics::EpisodeMetrics> episodes;
  nlohmann::json per_episode = nlohmann::json::array();
  for (int e = 0; e < o.episodes; ++e) {
    // Episode e flies scenario seed + e, as `coadm sim` and `coadm eval`.
    world.reset(o.seed + static_cast<uint64_t>(e));
    for (auto& u : uavs) u->reset();
    while (!world.episode_over()) {
      for (int i = 0; i < n; ++i) {
        const size_t u = static_cast<size_t>(i);
        std::span<float> a(actions.data() + u * sim::kActionDim, sim::kActionDim);
        if (world.state().status[u] != sim::UavStatus::kFlying) {
          std::fill(a.begin(), a.end(), 0.0f);
          continue;
        }
        seconds[u].push_back(uavs[u]->decide(world.observation(i), a));
      }
      world.step(actions);
    }
    const sim::Trajectory traj = recorder.trajectory(world);
    const metrics::EpisodeMetrics m = metrics::compute_episode(traj);
    std::string crashes;
    for (const auto& [cause, count] : m.crashes) {
      if (count > 0) crashes += fmt::format(" {}={}", cause, count);
    }
    fmt::print(
        "episode {}: {} in {:.1f} s, {}/{} UAVs at goal, crashes:{}, CT {} s, extra distance {} m, "
        "curvature {} 1/m, VSSIM {}\n",
        e, m.end, m.duration_s, m.uavs_done, m.n_uav, crashes.empty() ? " none" : crashes,
        fixed_number(m.completion_time_s, 1), fixed_number(m.extra_distance_m, 1),
        fixed_number(m.curvature_mean_inv_m, 4), fixed_number(m.vssim, 4));
    nlohmann::json j = metrics::to_json(m);
    j["episode"] = e;
    j["scenario_seed"] = world.scenario_seed();
    if (!o.out.empty()) {
      const std::string name = fmt::format("episode_{:04d}.ctraj", e);
      sim::write_trajectory((std::filesystem::path(o.out) / name).string(), traj);
      j["trajectory"] = name;
    }
    per_episode.push_back(j);
    episodes.push_back(m);
  }

  // The harness's aggregate: rates over every episode, the task metrics over
  // the successful ones.
  const metrics::AggregateMetrics a = metrics::aggregate(episodes);
  fmt::print("{}", metrics::summary_text(a));
  std::vector<double> all;
  nlohmann::json per_uav = nlohmann::json::array();
  for (const auto& s : seconds) {
    all.insert(all.end(), s.begin(), s.end());
    per_uav.push_back(to_json(latency_of(s)));
  }
  const Latency l = latency_of(all);
  fmt::print(
      "onboard decision latency per UAV decision: mean {:.1f} us, p99 {:.1f} us, max {:.1f} us "
      "({} decisions, {} module instances, one thread)\n",
      l.mean_us, l.p99_us, l.max_us, l.decisions, n);

  if (!o.out.empty()) {
    nlohmann::json summary;
    summary["command"] = "fly";
    summary["policy"] = o.policy;
    summary["algo"] = info.algo;
    summary["airframe"] = sim::to_string(cfg.airframe.type);
    summary["scenario"] = sim::to_string(cfg.scenario.type);
    summary["obstacles"] = cfg.scenario.obstacles;
    summary["seed"] = o.seed;
    summary["n_uav"] = n;
    summary["episodes"] = per_episode;
    summary["aggregate"] = metrics::to_json(a);
    summary["decision_latency"] = to_json(l);
    summary["decision_latency_per_uav"] = per_uav;
    write_text_atomic(std::filesystem::path(o.out) / "summary.json", summary.dump(2) + "\n");
    fmt::print("wrote {}/summary.json and {} trajectory file(s)\n", o.out, o.episodes);
  }
}

}  // namespace

void add_fly_command(CLI::App& app) {
  auto o = std::make_shared<FlyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "fly",
      "fly a swarm where every UAV runs its own onboard module (libcoadm_onboard) on its own "
      "observation: outcome, metrics, decision latency");
  cmd->add_option("--policy", o->policy, "actor file (actor.pt of coadm train)")->required();
  o->world.add_to(*cmd);
  cmd->add_option("--seed", o->seed, "scenario seed of the first episode (episode e: seed + e)")
      ->check(seed_check())
      ->capture_default_str();
  cmd->add_option("--episodes", o->episodes, "number of episodes")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--out", o->out,
                  "write summary.json and the trajectories here (default: nothing)");
  cmd->callback([o] { run_fly(*o); });
}

}  // namespace coadm::cli
