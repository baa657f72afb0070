#include "eval/experiment.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/files.hpp"
#include "core/format.hpp"
#include "core/process.hpp"
#include "core/hash.hpp"
#include "eval/jobs.hpp"
#include "metrics/metrics.hpp"
#include "rl/train_config.hpp"
#include "sim/config.hpp"

namespace coadm::eval {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The paper's Fig. 6 claims for the dual experience pool.
constexpr double kPaperTimeSavedPct = 25.71, kPaperRewardGainPct = 64.71;

// What a training config trains with that its file's content does not hold:
// its world's decisions and its pools' sizes under the plan's preset (the
// demo preset shrank every pool to 20,000 decisions until section 11 of
// docs/results/planner-free.md; a file that names 50,000 now has 50,000).
nlohmann::json config_decisions(const std::string& config, const std::string& preset) {
  const rl::TrainConfig c = rl::load_train_config(config, rl::preset_from_string(preset));
  return {{"world", world_decisions(sim::resolve_world_config(c.airframe, c.scenario).scenario)},
          {"pools", {c.safety_buffer, c.danger_buffer}}};
}

// The plan's training-relevant part: a directory trained under another plan
// is refused. The configuration counts by its content as loaded, bases
// applied (the experiment directory and the checkout may move), and by its
// world and pools.
nlohmann::json plan_identity(const AblationPlan& p) {
  nlohmann::json id = {{"config", fs::path(p.config).filename().string()},
                       {"config_fnv1a", fmt::format("{:016x}", fnv1a(rl::resolved_train_yaml(p.config)))},
                       {"preset", p.preset}, {"minutes", p.minutes}, {"steps", p.steps},
                       {"obstacles", p.obstacles}, {"envs", p.envs}, {"eval_every", p.eval_every},
                       {"parts", p.parts}};
  id.update(config_decisions(p.config, p.preset));
  // Since the no-dual-pool arm's one pool holds both pools' memory (it held
  // safety_buffer alone before): a directory trained under the old meaning is
  // refused, not mixed with runs of the new one.
  if (std::find(p.parts.begin(), p.parts.end(), "dual-pool") != p.parts.end()) {
    id["no_dual_pool"] = "one pool of safety_buffer + danger_buffer";
  }
  // Lever arms only where there are some: an ablation-only directory keeps
  // the identity it had before lever arms existed.
  for (const LeverArm& a : p.levers) {
    nlohmann::json lever = {{"name", a.name},
                            {"config", fs::path(a.config).filename().string()},
                            {"config_fnv1a", fmt::format("{:016x}", fnv1a(rl::resolved_train_yaml(a.config)))}};
    lever.update(config_decisions(a.config, p.preset));
    id["levers"].push_back(lever);
  }
  return id;
}

// Rows of a CSV file with a header: column name -> values (as text).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1 : static_cast<int>(it - header.begin());
  }
};

Csv read_csv(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw UserError("cannot read " + path.string());
  Csv c;
  std::string line;
  if (std::getline(in, line)) c.header = split_fields(line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    auto r = split_fields(line);
    if (r.size() == c.header.size()) c.rows.push_back(std::move(r));
  }
  return c;
}

double num(const std::string& s) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    return used == s.size() ? v : kNaN;
  } catch (const std::exception&) {
    return kNaN;
  }
}

std::string arm_name(const std::string& part) { return part.empty() ? "full" : "no-" + part; }

// "mean ± ci (n=k)"; a single run has no interval: "mean (n=1)".
std::string val(const metrics::MeanCi& m, const char* spec = "{:.3f}", double scale = 1.0,
                const char* suffix = "") {
  if (m.n == 0 || !std::isfinite(m.mean)) return "-";
  const std::string mean = fmt::format(fmt::runtime(spec), scale * m.mean) + suffix;
  if (m.n < 2) return fmt::format("{} (n={})", mean, m.n);
  return fmt::format("{} ± {} (n={})", mean, fmt::format(fmt::runtime(spec), scale * m.ci95), m.n);
}
std::string pct(const metrics::MeanCi& m) { return val(m, "{:.0f}", 100.0, "%"); }
// A CSV cell; empty where there is no value.
std::string csv_num(double v) { return csv_number(v, ""); }

}  // namespace

LeverArm parse_lever_arm(const std::string& text) {
  const size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw UserError("--arm '" + text + "': expected NAME=CONFIG (for example nstep5=configs/train/levers/mr-nstep5.yaml)");
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

void validate_plan(const AblationPlan& p) {
  if (p.config.empty() || !fs::is_regular_file(p.config)) {
    throw UserError("--config: no training YAML at '" + p.config + "'");
  }
  rl::preset_from_string(p.preset);  // throws with the expected names
  if (p.seeds < 1) throw UserError(fmt::format("--seeds {}: must be at least 1", p.seeds));
  if (p.parallel < 1) throw UserError(fmt::format("--parallel {}: must be at least 1", p.parallel));
  if (!(p.threshold > 0.0 && p.threshold <= 1.0)) {
    throw UserError(fmt::format("--threshold {}: must be in (0, 1]", p.threshold));
  }
  if (p.parts.empty() && p.levers.empty()) {
    throw UserError("--ablate: name at least one part, or give a lever arm (--arm NAME=CONFIG)");
  }
  rl::TrainConfig probe;
  rl::apply_ablation(probe, p.parts);  // unknown or repeated parts
  rl::load_train_config(p.config, rl::preset_from_string(p.preset));  // the file itself
  std::vector<std::string> names = {arm_name("")};
  for (const std::string& part : p.parts) names.push_back(arm_name(part));
  for (const LeverArm& a : p.levers) {
    const bool plain = !a.name.empty() && std::all_of(a.name.begin(), a.name.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
    });
    if (!plain) {
      throw UserError("--arm '" + a.name + "': a lever arm's name is lower-case letters, digits, '-' and '_' "
                      "(it names the arm's directory)");
    }
    if (std::find(names.begin(), names.end(), a.name) != names.end()) {
      throw UserError("--arm '" + a.name + "': that arm name is taken (full, no-<part> and every lever arm "
                      "must differ)");
    }
    names.push_back(a.name);
    if (!fs::is_regular_file(a.config)) {
      throw UserError("--arm " + a.name + ": no training YAML at '" + a.config + "'");
    }
    rl::load_train_config(a.config, rl::preset_from_string(p.preset));
  }
}

std::vector<AblationRun> plan_runs(const AblationPlan& p) {
  // Seed by seed (every arm's seed 1, then every arm's seed 2, ...): an
  // experiment stopped part-way has compared every arm on the same seeds.
  std::vector<AblationRun> runs;
  std::vector<std::string> arms = {""};
  arms.insert(arms.end(), p.parts.begin(), p.parts.end());
  for (int k = 1; k <= p.seeds; ++k) {
    for (const std::string& part : arms) {
      runs.push_back({arm_name(part), part, p.config, k,
                      (fs::path(p.out) / arm_name(part) / fmt::format("seed-{}", k)).string()});
    }
    for (const LeverArm& a : p.levers) {
      runs.push_back({a.name, "", a.config, k, (fs::path(p.out) / a.name / fmt::format("seed-{}", k)).string()});
    }
  }
  return runs;
}

void run_ablation_experiment(const AblationPlan& plan, const std::string& exe, bool progress) {
  validate_plan(plan);
  claim_experiment_dir(plan.out, plan_identity(plan).dump(2));

  // Each run's budget, for the progress line: world decisions when the plan
  // sets a decision budget (a time limit beside it only lifts the preset's
  // cap), else wall seconds when the runs are limited by time.
  rl::TrainConfig cfg = rl::load_train_config(plan.config, rl::preset_from_string(plan.preset));
  if (plan.minutes >= 0) cfg.max_minutes = plan.minutes;
  if (plan.steps > 0) cfg.stepsize = plan.steps;
  const bool by_time = cfg.max_minutes > 0 && plan.steps <= 0;
  const double budget = by_time ? cfg.max_minutes * 60.0 : static_cast<double>(cfg.stepsize);

  std::vector<TrainJob> jobs;
  for (const AblationRun& r : plan_runs(plan)) {
    TrainJob j;
    j.label = fmt::format("run {} seed {}", r.arm, r.seed);
    j.dir = r.dir;
    j.args = {exe, "train", "--config", r.config, "--preset", plan.preset, "--seed", std::to_string(r.seed),
              "--out", r.dir, "--quiet"};
    if (plan.minutes >= 0) j.args.insert(j.args.end(), {"--minutes", fmt::format("{}", plan.minutes)});
    if (plan.steps > 0) j.args.insert(j.args.end(), {"--steps", std::to_string(plan.steps)});
    if (plan.obstacles >= 0) j.args.insert(j.args.end(), {"--obstacles", std::to_string(plan.obstacles)});
    if (plan.envs > 0) j.args.insert(j.args.end(), {"--envs", std::to_string(plan.envs)});
    if (plan.eval_every >= 0) j.args.insert(j.args.end(), {"--eval-every", std::to_string(plan.eval_every)});
    if (!r.ablated.empty()) j.args.insert(j.args.end(), {"--ablate", r.ablated});
    jobs.push_back(std::move(j));
  }
  run_train_jobs(jobs, plan.parallel, budget, by_time, "ablation", progress);
  write_ablation_results(plan);
}

RunOutcome read_run_outcome(const std::string& eval_csv, double threshold) {
  const Csv c = read_csv(eval_csv);
  const int cw = c.col("wall_s"), cs = c.col("env_steps"), csr = c.col("success_rate"),
            cr = c.col("return_mean"), cv = c.col("vssim"), ct = c.col("completion_time_s"),
            ce = c.col("eval_episodes"), cu = c.col("updates"), cd = c.col("uav_done_rate");
  if (cu < 0 || cw < 0 || cs < 0 || csr < 0 || cr < 0 || cv < 0 || ct < 0 || ce < 0 || cd < 0) {
    throw UserError(eval_csv + ": not a training eval.csv (columns missing)");
  }
  // Counts read back as whole numbers: a cell that holds none (nan, negative,
  // beyond 2^53) names itself instead of becoming an undefined conversion.
  const auto whole = [&](const std::vector<std::string>& row, int col, const char* name) {
    const double x = num(row[static_cast<size_t>(col)]);
    if (!std::isfinite(x) || x < 0 || x > 9007199254740992.0) {
      throw UserError(fmt::format("{}: column {} holds '{}', not a count", eval_csv, name, row[static_cast<size_t>(col)]));
    }
    return static_cast<int64_t>(x);
  };
  RunOutcome o;
  o.evaluations = static_cast<int>(c.rows.size());
  if (c.rows.empty()) return o;
  for (const auto& row : c.rows) o.best_success = std::max(o.best_success, num(row[static_cast<size_t>(csr)]));
  for (const auto& row : c.rows) {
    if (num(row[static_cast<size_t>(csr)]) >= threshold - 1e-9) {
      o.time_to_threshold_s = num(row[static_cast<size_t>(cw)]);
      o.decisions_to_threshold = whole(row, cs, "env_steps");
      break;
    }
  }
  const auto& last = c.rows.back();
  o.final_success = num(last[static_cast<size_t>(csr)]);
  o.final_return = num(last[static_cast<size_t>(cr)]);
  o.final_uav_done = num(last[static_cast<size_t>(cd)]);
  const double successes = o.final_success * static_cast<double>(whole(last, ce, "eval_episodes"));
  if (!std::isfinite(successes) || successes < 0 || successes > 1e9) {
    throw UserError(fmt::format("{}: success_rate '{}' of the last evaluation is no rate", eval_csv,
                                last[static_cast<size_t>(csr)]));
  }
  o.final_successes = static_cast<int>(std::lround(successes));
  o.final_vssim = o.final_successes > 0 ? num(last[static_cast<size_t>(cv)]) : kNaN;
  o.final_ct_s = o.final_successes > 0 ? num(last[static_cast<size_t>(ct)]) : kNaN;
  o.wall_s = num(last[static_cast<size_t>(cw)]);
  o.env_steps = whole(last, cs, "env_steps");
  o.updates = whole(last, cu, "updates");
  return o;
}

void write_ablation_results(const AblationPlan& plan) {
  const std::vector<AblationRun> runs = plan_runs(plan);
  std::ostringstream rows;
  rows << "arm,ablated,seed,evaluations,wall_s,env_steps,updates,final_success,final_return,final_vssim,"
          "final_successes,final_ct_s,time_to_threshold_s,decisions_to_threshold,final_uav_done,config\n";
  struct Arm {
    std::vector<double> success, uav_done, ret, vssim, ct, t_thr, d_thr, steps, updates;
    int runs = 0, reached = 0;
  };
  std::vector<std::string> order;
  std::map<std::string, Arm> arms;
  for (const AblationRun& r : runs) {
    if (std::find(order.begin(), order.end(), r.arm) == order.end()) order.push_back(r.arm);
    if (!fs::exists(fs::path(r.dir) / "done")) continue;
    const RunOutcome o = read_run_outcome((fs::path(r.dir) / "eval.csv").string(), plan.threshold);
    rows << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", r.arm, r.ablated, r.seed,
                        o.evaluations, csv_num(o.wall_s), o.env_steps, o.updates, csv_num(o.final_success),
                        csv_num(o.final_return), csv_num(o.final_vssim), o.final_successes,
                        csv_num(o.final_ct_s),
                        o.time_to_threshold_s >= 0 ? csv_num(o.time_to_threshold_s) : "",
                        o.decisions_to_threshold >= 0 ? std::to_string(o.decisions_to_threshold) : "",
                        csv_num(o.final_uav_done), fs::path(r.config).filename().string());
    Arm& a = arms[r.arm];
    ++a.runs;
    a.success.push_back(o.final_success);
    a.uav_done.push_back(o.final_uav_done);
    a.ret.push_back(o.final_return);
    a.vssim.push_back(o.final_vssim);
    a.ct.push_back(o.final_ct_s);
    a.steps.push_back(static_cast<double>(o.env_steps));
    a.updates.push_back(static_cast<double>(o.updates));
    if (o.time_to_threshold_s >= 0) {
      ++a.reached;
      a.t_thr.push_back(o.time_to_threshold_s);
      a.d_thr.push_back(static_cast<double>(o.decisions_to_threshold));
    }
  }
  write_text_atomic(fs::path(plan.out) / "runs.csv", rows.str());

  const int thr = static_cast<int>(std::lround(100 * plan.threshold));
  std::ostringstream sum, md;
  sum << "arm,runs,reached_threshold,metric,mean,ci95,n\n";
  md << fmt::format("# {}: {} (preset {}", plan.levers.empty() ? "Ablation" : "Ablation and lever arms",
                    plan.config, plan.preset);
  if (plan.minutes >= 0) md << fmt::format(", {} min per run", plan.minutes);
  if (plan.steps > 0) md << fmt::format(", {} world decisions per run", plan.steps);
  if (plan.obstacles >= 0) md << fmt::format(", {} obstacles", plan.obstacles);
  md << fmt::format(", training seeds 1..{})\n\n", plan.seeds);
  md << "Every run evaluates its deterministic actor on the trainer's fixed validation seeds "
        "(1000001..); finals are each run's last evaluation. Values: mean ± 95% CI over the "
        "training seeds (n = the runs the mean averages); VSSIM and CT average the runs whose last "
        "evaluation had a successful episode; the time and decisions to the threshold average the "
        "runs that reached it; UAVs at goal is the share of the UAVs that reached their goals in the "
        "last evaluation (it moves before the swarm's success does).\n\n";
  if (!plan.levers.empty()) {
    md << fmt::format("Arms: `full` and the ablations train from `{}`", plan.config);
    for (const LeverArm& a : plan.levers) md << fmt::format("; `{}` from `{}`", a.name, a.config);
    md << ".\n\n";
  }
  md << fmt::format("| arm | runs | success (final) | UAVs at goal (final) | return (final) | VSSIM | CT [s] | "
                    "reached {}% | wall to {}% [min] | decisions to {}% |\n",
                    thr, thr, thr);
  md << "|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, std::map<std::string, metrics::MeanCi>> stats;
  for (const std::string& name : order) {
    const Arm& a = arms[name];
    auto& s = stats[name];
    s["final_success"] = metrics::mean_ci(a.success);
    s["final_uav_done"] = metrics::mean_ci(a.uav_done);
    s["final_return"] = metrics::mean_ci(a.ret);
    s["final_vssim"] = metrics::mean_ci(a.vssim);
    s["final_ct_s"] = metrics::mean_ci(a.ct);
    s["time_to_threshold_s"] = metrics::mean_ci(a.t_thr);
    s["decisions_to_threshold"] = metrics::mean_ci(a.d_thr);
    s["env_steps"] = metrics::mean_ci(a.steps);
    s["updates"] = metrics::mean_ci(a.updates);
    for (const auto& [metric, m] : s) {
      sum << fmt::format("{},{},{},{},{},{},{}\n", name, a.runs, a.reached, metric,
                         m.n > 0 ? csv_num(m.mean) : "", m.n > 0 ? csv_num(m.ci95) : "", m.n);
    }
    metrics::MeanCi minutes = s["time_to_threshold_s"];
    minutes.mean /= 60.0;
    minutes.ci95 /= 60.0;
    md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {}/{} | {} | {} |\n", name, a.runs,
                      pct(s["final_success"]), pct(s["final_uav_done"]), val(s["final_return"], "{:.1f}"),
                      val(s["final_vssim"]),
                      val(s["final_ct_s"], "{:.1f}"), a.reached, a.runs, val(minutes, "{:.1f}"),
                      val(s["decisions_to_threshold"], "{:.0f}"));
  }
  write_text_atomic(fs::path(plan.out) / "summary.csv", sum.str());

  // What each part costs in throughput: the same budget buys how many
  // world decisions and learner updates.
  if (stats.count("full")) {
    const double fs_ = stats["full"]["env_steps"].mean, fu = stats["full"]["updates"].mean;
    md << "\n## Throughput within the budget\n\n"
          "| arm | world decisions | learner updates | decisions vs full | updates vs full |\n"
          "|---|---|---|---|---|\n";
    for (const std::string& name : order) {
      auto& s = stats[name];
      auto rel = [](double v, double ref) {
        return ref > 0 && std::isfinite(v) ? fmt::format("{:+.1f}%", 100.0 * (v - ref) / ref) : std::string("-");
      };
      md << fmt::format("| {} | {} | {} | {} | {} |\n", name, val(s["env_steps"], "{:.0f}"),
                        val(s["updates"], "{:.0f}"), rel(s["env_steps"].mean, fs_),
                        rel(s["updates"].mean, fu));
    }
  }

  // The dual pool as the paper states its effect (Fig. 6).
  std::ostringstream fig6;
  fig6 << "claim,paper_pct,measured_pct,full,ablated\n";
  if (stats.count("full") && stats.count("no-dual-pool")) {
    const metrics::MeanCi tf = stats["full"]["time_to_threshold_s"],
                          tn = stats["no-dual-pool"]["time_to_threshold_s"];
    const metrics::MeanCi rf = stats["full"]["final_return"], rn = stats["no-dual-pool"]["final_return"];
    const double saved = (tf.n > 0 && tn.n > 0) ? 100.0 * (tn.mean - tf.mean) / tn.mean : kNaN;
    const double gained =
        (rf.n > 0 && rn.n > 0 && rn.mean != 0.0) ? 100.0 * (rf.mean - rn.mean) / std::abs(rn.mean) : kNaN;
    fig6 << fmt::format("training time saved by the dual pool,{},{},{},{}\n", kPaperTimeSavedPct,
                        csv_num(saved), csv_num(tf.mean), csv_num(tn.mean));
    fig6 << fmt::format("reward gained by the dual pool,{},{},{},{}\n", kPaperRewardGainPct,
                        csv_num(gained), csv_num(rf.mean), csv_num(rn.mean));
    md << "\n## The dual experience pool against the paper's Fig. 6\n\n";
    md << "| effect of the dual pool | paper | measured |\n|---|---|---|\n";
    md << fmt::format("| training time saved (wall time to {}% success, full against no-dual-pool) | "
                      "{:.2f}% | {} |\n",
                      thr, kPaperTimeSavedPct,
                      std::isfinite(saved)
                          ? fmt::format("{:.1f}% ({:.1f} against {:.1f} min)", saved, tf.mean / 60, tn.mean / 60)
                          : std::string("- (an arm never reached the threshold)"));
    md << fmt::format("| reward gained (final validation return) | {:.2f}% | {} |\n", kPaperRewardGainPct,
                      std::isfinite(gained)
                          ? fmt::format("{:.1f}% ({:.1f} against {:.1f})", gained, rf.mean, rn.mean)
                          : std::string("-"));
  }
  write_text_atomic(fs::path(plan.out) / "fig6.csv", fig6.str());
  if (plan.plots) {
    if (run_plot_script("plot_ablation.py", {plan.out})) {
      md << fmt::format("\nPlots: `curves.png` (validation success, UAVs at goal and return against {}, mean "
                        "and 95% band over seeds), `fig6.png` (the paper's claims beside the measured values).\n",
                        plan.steps > 0 ? "world decisions" : "wall time");
    }
  }
  write_text_atomic(fs::path(plan.out) / "ablation.md", md.str());
}

nlohmann::json world_decisions(const sim::ScenarioConfig& s) {
  return {{"geofence_m", sim::geofence_half_width(s)}, {"tree_height", s.tree_height}};
}

}  // namespace coadm::eval
