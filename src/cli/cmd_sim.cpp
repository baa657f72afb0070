// coadm sim: fly episodes with the scripted reference controller and write
// their trajectories and a JSON summary.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "core/error.hpp"
#include "core/files.hpp"
#include "core/process.hpp"
#include "core/progress.hpp"
#include "sim/rollout.hpp"
#include "sim/scripted.hpp"
#include "sim/trajectory.hpp"
#include "sim/world.hpp"

namespace coadm::cli {

namespace {

struct SimOptions {
  WorldOptions world;
  uint64_t seed = 1;
  int episodes = 1;
  int plots = 3;
  std::string out = "out/sim";
};

}  // namespace

bool plot_trajectory(const std::string& traj) {
  return run_plot_script("plot_trajectory.py", {traj});
}

namespace {

void run_sim(const SimOptions& o) {
  const sim::WorldConfig cfg = o.world.resolve();
  ensure_directory(o.out);
  sim::World world(cfg, o.seed);
  sim::TrajectoryRecorder recorder;
  world.set_observer(&recorder);
  sim::PotentialFieldPolicy policy;
  policy.configure(world.policy_spec());
  spdlog::info("sim: {} x {} in {} ({} obstacles), seed {}, {} episode(s) -> {}",
               cfg.episode.n_uav, sim::to_string(cfg.airframe.type),
               sim::to_string(cfg.scenario.type), cfg.scenario.obstacles, o.seed, o.episodes, o.out);

  const int max_decisions =
      static_cast<int>(std::ceil(cfg.episode.time_limit_s / cfg.episode.decision_dt_s));
  Progress progress("sim", static_cast<uint64_t>(o.episodes) * static_cast<uint64_t>(max_decisions),
                    "decisions");
  nlohmann::json episodes = nlohmann::json::array();
  uint64_t decisions = 0;
  int successes = 0;
  for (int e = 0; e < o.episodes; ++e) {
    // Episode e flies scenario seed + e, so any episode can be replayed alone.
    world.reset(o.seed + static_cast<uint64_t>(e));
    sim::rollout(world, policy, INT64_MAX, [&](const sim::World& w) {
      progress.update(decisions + static_cast<uint64_t>(w.state().decision),
                      fmt::format("episode {}/{} t={:.1f}s", e + 1, o.episodes, w.state().time_s));
    });
    decisions += static_cast<uint64_t>(max_decisions);
    const std::string name = fmt::format("episode_{:04d}.ctraj", e);
    sim::write_trajectory((std::filesystem::path(o.out) / name).string(),
                          recorder.trajectory(world));
    nlohmann::json r = sim::episode_result(world);
    r["episode"] = e;
    r["scenario_seed"] = world.scenario_seed();
    r["trajectory"] = name;
    successes += r["success"].get<bool>();
    episodes.push_back(r);
  }
  progress.finish(fmt::format("{}/{} episodes successful", successes, o.episodes));
  int plotted = 0;
  for (int e = 0; e < std::min(o.episodes, o.plots); ++e) {
    plotted += plot_trajectory(
        (std::filesystem::path(o.out) / fmt::format("episode_{:04d}.ctraj", e)).string());
  }

  nlohmann::json summary;
  summary["command"] = "sim";
  summary["controller"] = policy.name();
  summary["airframe"] = sim::to_string(cfg.airframe.type);
  summary["scenario"] = sim::to_string(cfg.scenario.type);
  summary["obstacles"] = cfg.scenario.obstacles;
  summary["seed"] = o.seed;
  summary["n_uav"] = cfg.episode.n_uav;
  summary["success_rate"] = static_cast<double>(successes) / o.episodes;
  summary["episodes"] = episodes;
  write_text_atomic(std::filesystem::path(o.out) / "summary.json", summary.dump(2) + "\n");

  for (const auto& r : episodes) {
    double path = 0;
    for (const auto& p : r["path_length_m"]) path += p.get<double>();
    std::string crashes;
    for (auto& [cause, count] : r["crashes"].items()) {
      if (count.get<int>() > 0) crashes += fmt::format(" {}={}", cause, count.get<int>());
    }
    fmt::print("episode {}: {} in {:.1f} s, {}/{} UAVs at goal, crashes:{}, mean path {:.1f} m\n",
               r["episode"].get<int>(), r["end"].get<std::string>(), r["time_s"].get<double>(),
               r["uavs_done"].get<int>(), cfg.episode.n_uav, crashes.empty() ? " none" : crashes,
               path / cfg.episode.n_uav);
  }
  fmt::print("wrote {}/summary.json, {} trajectory file(s) and {} plot(s)\n", o.out, o.episodes,
             plotted);
}

}  // namespace

void add_sim_command(CLI::App& app) {
  auto opts = std::make_shared<SimOptions>();
  CLI::App* cmd = app.add_subcommand(
      "sim", "fly episodes with the scripted reference controller; write trajectories + summary");
  opts->world.add_to(*cmd);
  cmd->add_option("--seed", opts->seed, "scenario seed of the first episode")
      ->check(seed_check())
      ->capture_default_str();
  cmd->add_option("--episodes", opts->episodes, "number of episodes (seeds seed .. seed+N-1)")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--out", opts->out, "output directory")->capture_default_str();
  cmd->add_option("--plots", opts->plots,
                  "plot the first N episodes as PNG (top view + altitude); 0 for none")
      ->check(seed_check())
      ->capture_default_str();
  cmd->callback([opts] { run_sim(*opts); });
}

void add_describe_obs_command(CLI::App& app) {
  auto opts = std::make_shared<WorldOptions>();
  CLI::App* cmd = app.add_subcommand("describe-obs", "print the observation and state layouts");
  opts->add_to(*cmd);
  cmd->callback([opts] {
    const sim::WorldConfig c = opts->resolve();
    fmt::print("{}", sim::ObsLayout::make(c.sensor, c.episode.n_uav).describe());
  });
}

void add_check_config_command(CLI::App& app) {
  auto opts = std::make_shared<WorldOptions>();
  CLI::App* cmd = app.add_subcommand(
      "check-config", "load and validate an airframe and scenario config; exit 2 on errors");
  opts->add_to(*cmd);
  cmd->callback([opts] {
    const sim::WorldConfig c = opts->resolve();
    fmt::print("ok: {} x {} in {}, {} obstacles, decision every {} s ({} physics steps)\n",
               c.episode.n_uav, sim::to_string(c.airframe.type), sim::to_string(c.scenario.type),
               c.scenario.obstacles, c.episode.decision_dt_s, sim::substeps(c.episode));
  });
}

void add_traj_command(CLI::App& app) {
  auto files = std::make_shared<std::vector<std::string>>();
  auto csv = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("traj", "print a summary of trajectory files, or export CSV");
  cmd->add_option("files", *files, "trajectory files (.ctraj)")->required();
  cmd->add_option("--csv", *csv,
                  "write the frames of the (single) trajectory as CSV: t, uav, then uav_fields");
  cmd->callback([files, csv] {
    if (!csv->empty()) {
      if (files->size() != 1) throw UserError("--csv takes exactly one trajectory file");
      const sim::Trajectory t = sim::read_trajectory(files->front());
      write_file_atomic(*csv, [&](std::ostream& os) {
        os << "t,uav";
        for (const auto& f : t.header["uav_fields"]) os << ',' << f.get<std::string>();
        os << '\n';
        os.precision(17);
        for (size_t k = 0; k < t.n_frames(); ++k) {
          for (int i = 0; i < t.n_uav; ++i) {
            os << t.time[k] << ',' << i;
            const double* u = t.uav(k, i);
            for (int j = 0; j < sim::kTrajUavFields; ++j) os << ',' << u[j];
            os << '\n';
          }
        }
      });
      fmt::print("wrote {} ({} frames x {} UAVs)\n", *csv, t.n_frames(), t.n_uav);
      return;
    }
    for (const auto& f : *files) {
      const sim::Trajectory t = sim::read_trajectory(f);
      const auto& h = t.header;
      const auto& obs = h["scenario"]["obstacles"];
      const auto walls = std::count_if(obs.begin(), obs.end(), [](const auto& o) {
        return o.contains("geofence") && o["geofence"].is_boolean() && o["geofence"].template get<bool>();
      });
      const double fence = h["scenario"].value("geofence_m", 0.0);
      fmt::print("{}: {} x {} in {} (seed {}), {} frames over {:.1f} s, {} obstacles{}, end: {}\n", f,
                 t.n_uav, h["airframe"]["type"].get<std::string>(),
                 h["scenario"]["type"].get<std::string>(), h["scenario"]["seed"].get<uint64_t>(),
                 t.n_frames(), t.time.empty() ? 0.0 : t.time.back(), obs.size() - static_cast<size_t>(walls),
                 fence > 0 ? fmt::format(" within a geofence at |y| = {:.1f} m", fence) : std::string(),
                 h["result"]["end"].get<std::string>());
    }
  });
}

}  // namespace coadm::cli
