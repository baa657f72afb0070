#include "eval/paper.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/files.hpp"
#include "core/format.hpp"
#include "core/process.hpp"
#include "core/hash.hpp"
#include "core/progress.hpp"
#include "eval/evaluation.hpp"
#include "eval/experiment.hpp"
#include "eval/jobs.hpp"
#include "rl/train_config.hpp"
#include "sim/config.hpp"

namespace coadm::eval {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Fewer successful episodes than this and a method's similarity and
// curvature are shown but not compared (ranks, "lowest", gains).
constexpr int kMinSuccesses = 5;
bool comparable(const metrics::MeanCi& m) { return m.n >= kMinSuccesses && std::isfinite(m.mean); }
// Paired comparisons with fewer pairs than this are not put into words.
constexpr int kPairsForWords = 10;

// The paper's numbers: Table 5 (VSSIM) and the gains of its text, in the
// order APFCP, APPATT, MA2D3QN, PICO, QMIX, MATD3, MADDPG (COADM's own VSSIM last).
struct PaperRow {
  const char* method;
  double vssim_mr, vssim_fw, sim_gain_mr, sim_gain_fw, stab_gain_mr, stab_gain_fw;
};
constexpr PaperRow kPaper[] = {
    {"apfcp", 0.171, 0.283, 31.54, 43.65, 47.13, 83.45},
    {"appatt", 0.173, 0.332, 32.31, 68.53, 129.75, 515.83},
    {"ma2d3qn", 0.162, 0.294, 24.62, 49.24, 62.75, 159.27},
    {"pico", 0.160, 0.243, 23.08, 23.39, 24.54, 32.94},
    {"qmix", 0.193, 0.356, 48.46, 80.71, 72.12, 219.35},
    {"matd3", 0.210, 0.425, 61.54, 115.23, 87.45, 332.82},
    {"maddpg", 0.232, 0.399, 78.46, 102.54, 117.54, 615.08},
    {"coadm", 0.130, 0.197, kNaN, kNaN, kNaN, kNaN},
};

const PaperRow* paper_row(const std::string& m) {
  for (const PaperRow& r : kPaper) {
    if (m == r.method) return &r;
  }
  return nullptr;
}

std::string train_dir(const PaperPlan& p, const std::string& algo, const std::string& airframe) {
  return (fs::path(p.out) / "train" / (algo + "-" + airframe)).string();
}

// One recipe per algorithm for both airframes (--uav picks its block).
std::string config_of(const std::string& algo) { return rl::default_train_config(algo); }

std::string scenario_of(const PaperPlan& p) { return p.scenario.empty() ? "forest" : p.scenario; }

nlohmann::json plan_identity(const PaperPlan& p) {
  nlohmann::json configs = nlohmann::json::object();
  for (const std::string& a : rl::algorithms()) {
    for (const std::string& u : paper_airframes()) {
      configs[a + "-" + u] = fmt::format("{:016x}", fnv1a(rl::resolved_train_yaml(config_of(a), u)));
    }
  }
  // The evaluation world's flight area and tree heights (world decisions the
  // files' hashes do not hold).
  nlohmann::json world = nlohmann::json::object();
  for (const std::string& u : paper_airframes()) {
    world[u] = world_decisions(sim::resolve_world_config(u, scenario_of(p)).scenario);
  }
  return {{"minutes_per_run", p.minutes_per_run}, {"steps_per_run", p.steps_per_run}, {"seed", p.seed},
          {"train_obstacles", p.train_obstacles},   {"scenario", scenario_of(p)},       {"quick", p.quick},
          {"configs", configs},                     {"world", world}};
}

// A CSV cell; empty where there is no value.
std::string csv_num(double v) { return csv_number(v, ""); }
std::string fixed(double v, int prec) { return std::isfinite(v) ? fmt::format("{:.{}f}", v, prec) : "-"; }
std::string mean_ci(const metrics::MeanCi& m, int prec) {
  if (m.n == 0 || !std::isfinite(m.mean)) return "- (n=0)";
  if (m.n == 1) return fmt::format("{:.{}f} (n=1)", m.mean, prec);
  return fmt::format("{:.{}f} ± {:.{}f} (n={})", m.mean, prec, m.ci95, prec, m.n);
}
double gain_pct(double baseline, double coadm) {
  return std::isfinite(baseline) && std::isfinite(coadm) && coadm != 0 ? 100.0 * (baseline - coadm) / coadm : kNaN;
}
double total_crash_rate(const metrics::AggregateMetrics& a) {
  double t = 0;
  for (const auto& [cause, r] : a.crash_rate) t += r;
  return t;
}

// Spearman rank correlation (no ties expected among the paper's values).
double spearman(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  if (n < 3) return kNaN;
  auto ranks = [n](const std::vector<double>& v) {
    std::vector<size_t> idx(n);
    for (size_t i = 0; i < n; ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return v[a] < v[b]; });
    std::vector<double> r(n);
    for (size_t k = 0; k < n; ++k) r[idx[k]] = static_cast<double>(k);
    return r;
  };
  const auto rx = ranks(x), ry = ranks(y);
  double d2 = 0;
  for (size_t i = 0; i < n; ++i) d2 += (rx[i] - ry[i]) * (rx[i] - ry[i]);
  const double nn = static_cast<double>(n);
  return 1.0 - 6.0 * d2 / (nn * (nn * nn - 1.0));
}

}  // namespace

const std::vector<std::string>& paper_methods() {
  static const std::vector<std::string> m = {"coadm", "qmix",   "ma2d3qn", "matd3", "maddpg",
                                             "apfcp", "appatt", "pico",    "orca"};
  return m;
}

const std::vector<std::string>& paper_airframes() {
  static const std::vector<std::string> a = {"multirotor", "fixedwing"};
  return a;
}

double paper_vssim(const std::string& method, const std::string& airframe) {
  const PaperRow* r = paper_row(method);
  return r ? (airframe == "multirotor" ? r->vssim_mr : r->vssim_fw) : kNaN;
}
double paper_similarity_gain_pct(const std::string& method, const std::string& airframe) {
  const PaperRow* r = paper_row(method);
  return r ? (airframe == "multirotor" ? r->sim_gain_mr : r->sim_gain_fw) : kNaN;
}
double paper_stability_gain_pct(const std::string& method, const std::string& airframe) {
  const PaperRow* r = paper_row(method);
  return r ? (airframe == "multirotor" ? r->stab_gain_mr : r->stab_gain_fw) : kNaN;
}

void apply_quick(PaperPlan& p) {
  if (p.quick && p.scenario.empty()) p.scenario = rl::find_project_file("configs/scenarios/tiny.yaml");
}

void validate_paper_plan(const PaperPlan& p) {
  if (!(p.minutes_per_run > 0)) throw UserError(fmt::format("--minutes-per-run {}: must be positive", p.minutes_per_run));
  if (p.episodes < 1) throw UserError(fmt::format("--episodes {}: must be at least 1", p.episodes));
  if (p.obstacles.empty()) throw UserError("--obstacles: the list is empty");
  if (p.parallel < 1 || p.threads < 1) throw UserError("--parallel and --threads must be at least 1");
  for (const std::string& a : rl::algorithms()) {
    for (const std::string& u : paper_airframes()) rl::load_train_config(config_of(a), rl::Preset::kDemo, u);
  }
  if (!p.scenario.empty() && !fs::is_regular_file(p.scenario)) {
    throw UserError("--scenario: no scenario YAML at '" + p.scenario + "'");
  }
}

void run_paper_experiment(const PaperPlan& plan, const std::string& exe, bool progress) {
  validate_paper_plan(plan);
  claim_experiment_dir(plan.out, plan_identity(plan).dump(2));
  // ---- 1. train ----
  std::vector<TrainJob> jobs;
  for (const std::string& u : paper_airframes()) {
    for (const std::string& a : rl::algorithms()) {
      TrainJob j;
      j.label = fmt::format("training {} on the {}", a, u);
      j.dir = train_dir(plan, a, u);
      j.args = {exe,         "train",         "--config", config_of(a), "--uav",       u,
                "--preset",  "demo",          "--minutes", fmt::format("{}", plan.minutes_per_run),
                "--seed",    std::to_string(plan.seed), "--obstacles", std::to_string(plan.train_obstacles),
                "--out",     j.dir,           "--quiet"};
      if (plan.steps_per_run > 0) j.args.insert(j.args.end(), {"--steps", std::to_string(plan.steps_per_run)});
      if (!plan.scenario.empty()) j.args.insert(j.args.end(), {"--scenario", plan.scenario});
      if (plan.quick || !plan.plots) j.args.push_back("--no-plots");
      jobs.push_back(std::move(j));
    }
  }
  // One progress line over the whole experiment, the stage in its label.
  Progress line("paper [1/2 train]", 0, "run-s", progress ? stderr : nullptr);
  const bool by_steps = plan.steps_per_run > 0;
  run_train_jobs(jobs, plan.parallel, by_steps ? static_cast<double>(plan.steps_per_run) : plan.minutes_per_run * 60.0,
                 !by_steps, "paper [1/2 train]", progress, &line);
  // ---- 2. evaluate ----
  EvalSpec spec;
  spec.methods = paper_methods();
  spec.airframes = paper_airframes();
  spec.scenario = scenario_of(plan);
  spec.obstacles = plan.obstacles;
  spec.episodes = plan.episodes;
  spec.seed = plan.eval_seed;
  spec.threads = plan.threads;
  spec.out = (fs::path(plan.out) / "eval").string();
  spec.plots = plan.plots;
  spec.progress_label = "paper [2/2 evaluate]";
  spec.progress = &line;
  spec.command_line = fmt::format("coadm experiment paper --out {} (stage 2)", plan.out);
  for (const std::string& u : paper_airframes()) {
    for (const std::string& a : rl::algorithms()) {
      const fs::path dir = train_dir(plan, a, u);
      const fs::path best = dir / "actor_best.pt";
      spec.policies[a + "@" + u] = (fs::exists(best) ? best : dir / "actor.pt").string();
    }
  }
  run_evaluation(spec);
  // ---- 3. report ----
  write_paper_report(plan);
  line.finish("report written");
}

void write_paper_report(const PaperPlan& plan) {
  const fs::path out(plan.out);
  const std::vector<EpisodeRow> all = read_episodes_csv((out / "eval" / "episodes.csv").string());
  // The plan's episodes only (a directory may hold more from a larger run).
  std::map<std::pair<std::string, std::string>, std::vector<metrics::EpisodeMetrics>> groups;
  for (const EpisodeRow& r : all) {
    if (r.episode >= plan.episodes ||
        std::find(plan.obstacles.begin(), plan.obstacles.end(), r.obstacles) == plan.obstacles.end()) {
      continue;
    }
    groups[{r.method, r.airframe}].push_back(r.m);
  }
  std::map<std::pair<std::string, std::string>, metrics::AggregateMetrics> agg;
  for (const auto& [key, eps] : groups) agg[key] = metrics::aggregate(eps);
  auto find = [&](const std::string& m, const std::string& u) -> const metrics::AggregateMetrics* {
    const auto it = agg.find({m, u});
    return it == agg.end() ? nullptr : &it->second;
  };
  // Each successful episode by scenario, for the paired comparisons.
  std::map<std::pair<std::string, std::string>, std::map<metrics::ScenarioKey, const metrics::EpisodeMetrics*>> done;
  for (const EpisodeRow& r : all) {
    if (r.episode < plan.episodes && r.m.success) done[{r.method, r.airframe}][{r.obstacles, r.scenario_seed}] = &r.m;
  }
  auto done_values = [&](const std::string& m, const std::string& u, int n, double metrics::EpisodeMetrics::*f) {
    std::map<metrics::ScenarioKey, double> v;
    const auto it = done.find({m, u});
    if (it == done.end()) return v;
    for (const auto& [key, e] : it->second) {
      if (key.first == n) v[key] = e->*f;
    }
    return v;
  };
  auto done_vssim = [&](const std::string& m, const std::string& u, int n) {
    return done_values(m, u, n, &metrics::EpisodeMetrics::vssim);
  };

  // table5.csv, gains.csv, training.csv
  std::ostringstream t5, gains, training;
  t5 << "airframe,method,episodes,successes,success_rate,uav_crash_rate,vssim,vssim_ci95,vssim_n,"
        "curvature_normalized,curvature_normalized_ci95,paper_vssim\n";
  gains << "airframe,method,similarity_gain_pct,paper_similarity_gain_pct,stability_gain_pct,"
           "paper_stability_gain_pct\n";
  training << "airframe,algo,evaluations,wall_s,env_steps,updates,final_success,best_success\n";
  std::ostringstream md;
  md << "# COADM against the paper's baselines\n\n";
  // What each method was given, first: the reader sees it before any number.
  md << "## What each method was given\n\n"
        "| Airframe | Method | Planner in training | Curriculum (obstacles) | Prediction network | Credit "
        "allocation | Dual pool | Wall time | World decisions | Updates | Validation success, last / best |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const std::string& u : paper_airframes()) {
    for (const std::string& a : rl::algorithms()) {
      const fs::path dir = train_dir(plan, a, u);
      const fs::path csv = dir / "eval.csv";
      if (!fs::exists(csv)) continue;
      const RunOutcome o = read_run_outcome(csv.string(), 0.8);
      training << fmt::format("{},{},{},{},{},{},{},{}\n", u, a, o.evaluations, csv_num(o.wall_s), o.env_steps,
                              o.updates, csv_num(o.final_success), csv_num(o.best_success));
      const nlohmann::json rj = fs::exists(dir / "run.json")
                                    ? nlohmann::json::parse(read_file((dir / "run.json").string()), nullptr, false)
                                    : nlohmann::json();
      auto field = [&](const char* k) -> nlohmann::json {
        return rj.is_object() && rj.contains(k) ? rj[k] : nlohmann::json();
      };
      auto yes_no = [](const nlohmann::json& v) {
        return v.is_boolean() ? (v.get<bool>() ? "yes" : "no") : v.is_number() ? (v.get<double>() > 0 ? "yes" : "no") : "?";
      };
      const nlohmann::json expert = field("expert"), cur = field("curriculum");
      std::string curriculum = "?";
      if (cur.is_object() && cur.value("steps", 0) > 0 && cur.value("obstacles_start", 0) != cur.value("obstacles_target", 0)) {
        curriculum = fmt::format("{} to {} over {} decisions", cur.value("obstacles_start", 0),
                                 cur.value("obstacles_target", 0), cur.value("steps", 0));
      } else if (cur.is_object()) {
        curriculum = "none";
      }
      md << fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} min | {} | {} | {:.0f}% / {:.0f}% |\n", u,
                        field("method").is_string() ? field("method").get<std::string>() : a,
                        expert.is_string() ? (expert.get<std::string>() == "none" ? std::string("none")
                                                                                  : expert.get<std::string>())
                                           : std::string("?"),
                        curriculum, yes_no(field("predictor")), yes_no(field("credit_weight")),
                        yes_no(field("dual_pool")), fixed(o.wall_s / 60.0, 1), o.env_steps, o.updates,
                        100 * o.final_success, 100 * o.best_success);
    }
  }
  md << "| multirotor, fixedwing | apfcp, appatt, pico, orca | (the planners themselves: no training) | | | | | "
        "| | | |\n\n"
        "The world is the same for every method: the scenario, its flight area, the reward each learned method "
        "trains on and the validation seeds it chooses its actor on.";
  for (const std::string& u : paper_airframes()) {
    const sim::ScenarioConfig s = sim::resolve_world_config(u, scenario_of(plan)).scenario;
    const double fence = sim::geofence_half_width(s);
    const std::string trees =
        s.type != sim::ScenarioType::kForest ? ""
        : s.tree_height == "ceiling"         ? ", trees to the flight area's top (flown around, never over)"
                                             : ", trees 1.6-2.4 x the flight altitude (they can be flown over)";
    md << fmt::format(" {}: {}{}.", u,
                      fence > 0 ? fmt::format("walls at |y| = {:.1f} m", fence) : std::string("open flanks"), trees);
  }
  md << "\n\n";
  md << fmt::format(
      "Reproduces Table 5, the gains of the paper's text and Fig. 7-10 (Zhao et al., Drones 2024, 8, 461). "
      "Every learned method trained {} per airframe ({} preset demo, seed {}, {} obstacles "
      "in training); all nine methods then flew the same scenario seeds {}..{} at {} obstacles, {} episode(s) "
      "each, in the {} scenario.{}\n\n",
      plan.steps_per_run > 0
          ? fmt::format("{} world decisions (at most {} min of wall time)", plan.steps_per_run,
                        fixed(plan.minutes_per_run, 2))
          : fmt::format("{} min of wall time", fixed(plan.minutes_per_run, 2)),
      "`coadm train`", plan.seed, plan.train_obstacles, plan.eval_seed,
      plan.eval_seed + static_cast<uint64_t>(plan.episodes) - 1, fmt::join(plan.obstacles, ", "), plan.episodes,
      scenario_of(plan),
      plan.quick ? " **Quick run (`--quick`): a pipeline check on a tiny world, not a measurement.**" : "");
  md << fmt::format("VSSIM (Eq. 18, dissimilarity 1 - SSIM, closer to 0 is better) and the normalized curvature "
                    "cur_nor (Eq. 17) average the successful episodes only (n), as the evaluation harness does: a "
                    "swarm that crashes early would look similar and smooth. A method with fewer than {} successful "
                    "episodes is shown but not compared. Gains are (baseline - COADM) / COADM, as the paper computes "
                    "them; positive means COADM is better.\n\n",
                    kMinSuccesses);

  // Paired per obstacle count: the comparison that can be read.
  md << fmt::format("## COADM paired with each method, per obstacle count\n\n"
                    "On the scenario seeds both flew to success; difference = COADM - other, mean ± 95% "
                    "half-width over the pairs (Student t); fewer than {} pairs are not put into words.\n\n"
                    "| Airframe | Obstacles | Other | Pairs | VSSIM difference | CT difference [s] | Extra distance "
                    "per UAV difference [m] | Curvature difference [1/m] |\n|---|---|---|---|---|---|---|---|\n",
                    kPairsForWords);
  for (const std::string& u : paper_airframes()) {
    for (int n : plan.obstacles) {
      for (const std::string& m : paper_methods()) {
        if (m == "coadm") continue;
        std::string cells;
        int pairs = 0;
        for (const auto& [f, prec] : {std::pair{&metrics::EpisodeMetrics::vssim, 3},
                                      std::pair{&metrics::EpisodeMetrics::completion_time_s, 1},
                                      std::pair{&metrics::EpisodeMetrics::extra_distance_per_uav_m, 1},
                                      std::pair{&metrics::EpisodeMetrics::curvature_mean_inv_m, 4}}) {
          const metrics::Paired pr = metrics::paired(done_values("coadm", u, n, f), done_values(m, u, n, f));
          pairs = std::max(pairs, pr.pairs);
          cells += pr.pairs == 0 ? " - |" : fmt::format(" {:+.{}f} ± {:.{}f} |", pr.diff.mean, prec, pr.diff.ci95, prec);
        }
        md << fmt::format("| {} | {} | {} | {} |{}\n", u, n, m, pairs, cells);
      }
    }
  }
  md << "\n## Table 5: formation similarity VSSIM\n\n"
        "The paper's layout: pooled over the obstacle counts, so each method's mean averages its own successful "
        "episodes (different scenarios per method); the paired table above compares methods.\n\n"
        "| Airframe | Method | VSSIM measured (95% CI, n) | Table 5 | Success | UAVs crashed |\n"
        "|---|---|---|---|---|---|\n";
  std::map<std::string, std::vector<std::string>> words;  // per airframe
  for (const std::string& u : paper_airframes()) {
    const metrics::AggregateMetrics* c = find("coadm", u);
    std::vector<double> measured, paper;
    for (const std::string& m : paper_methods()) {
      const metrics::AggregateMetrics* a = find(m, u);
      if (!a) continue;
      t5 << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", u, m, a->episodes, a->successes,
                        csv_num(a->success_rate), csv_num(total_crash_rate(*a)), csv_num(a->vssim.mean),
                        csv_num(a->vssim.ci95), a->vssim.n, csv_num(a->curvature_normalized_mean.mean),
                        csv_num(a->curvature_normalized_mean.ci95), csv_num(paper_vssim(m, u)));
      md << fmt::format("| {} | {} | {} | {} | {:.0f}% ({}/{}) | {:.0f}% |\n", u, m, mean_ci(a->vssim, 3),
                        fixed(paper_vssim(m, u), 3), 100 * a->success_rate, a->successes, a->episodes,
                        100 * total_crash_rate(*a));
      if (std::isfinite(paper_vssim(m, u)) && comparable(a->vssim)) {
        measured.push_back(a->vssim.mean);
        paper.push_back(paper_vssim(m, u));
      }
    }
    // In words, from paired comparisons only: COADM against each other
    // method on the scenarios both complete, per obstacle count.
    for (int n : plan.obstacles) {
      std::vector<std::string> lower, alike, higher, few;
      int compared = 0;
      for (const std::string& m : paper_methods()) {
        if (m == "coadm") continue;
        const metrics::Paired pr = metrics::paired(done_vssim("coadm", u, n), done_vssim(m, u, n));
        if (pr.pairs < kPairsForWords) {
          few.push_back(fmt::format("{} ({} pairs)", m, pr.pairs));
          continue;
        }
        ++compared;
        const std::string d = fmt::format("{} ({:+.3f} ± {:.3f}, {} pairs)", m, pr.diff.mean, pr.diff.ci95, pr.pairs);
        if (pr.diff.mean + pr.diff.ci95 < 0) {
          lower.push_back(d);
        } else if (pr.diff.mean - pr.diff.ci95 > 0) {
          higher.push_back(d);
        } else {
          alike.push_back(d);
        }
      }
      std::string w = fmt::format("**{}, {} obstacles** (VSSIM paired on the scenarios both complete, COADM - other): ", u, n);
      if (compared == 0) {
        w += fmt::format("no method shares {} successful scenarios with COADM, so nothing is compared", kPairsForWords);
      } else if (lower.size() == static_cast<size_t>(compared) && few.empty()) {
        w += fmt::format("agrees with the paper: COADM's formation is closer to the reference than every other "
                         "method's: {}", fmt::join(lower, "; "));
      } else {
        if (!lower.empty()) w += fmt::format("COADM lower (better) than {}. ", fmt::join(lower, "; "));
        if (!alike.empty()) w += fmt::format("Indistinguishable from {}. ", fmt::join(alike, "; "));
        if (!higher.empty()) w += fmt::format("COADM higher (worse) than {}. ", fmt::join(higher, "; "));
        w += lower.size() == static_cast<size_t>(compared) ? "Agreement with the paper cannot be told"
                                                           : "Does not agree with the paper (COADM lowest against every method)";
      }
      if (!few.empty()) w += fmt::format("; too few pairs (< {}) with {}", kPairsForWords, fmt::join(few, ", "));
      words[u].push_back(w + ".");
    }
    const double rho = spearman(measured, paper);
    if (std::isfinite(rho)) {
      words[u].push_back(fmt::format("**{}** (pooled over the counts, so over different episodes per method): the "
                                  "ranking of the {} paper methods with a comparable VSSIM (n >= 5) has Spearman "
                                  "rho = {:.2f} against Table 5's ({}).",
                                  u, measured.size(), rho,
                                  rho > 0.5 ? "similar order" : rho < -0.5 ? "reversed order" : "little relation"));
    }
    // Success: the paper reports none, but a similarity is only worth its successes.
    if (c) {
      std::string best_classical;
      double best_rate = -1;
      for (const char* m : {"apfcp", "appatt", "pico", "orca"}) {
        const metrics::AggregateMetrics* a = find(m, u);
        if (a && a->success_rate > best_rate) best_rate = a->success_rate, best_classical = m;
      }
      if (best_rate >= 0) {
        words[u].push_back(fmt::format("**{}**: COADM succeeded in {:.0f}% of the episodes, {} the best classical "
                                       "planner ({}, {:.0f}%){}.",
                                       u, 100 * c->success_rate,
                                       c->success_rate >= best_rate ? "at least as often as" : "less often than",
                                       best_classical, 100 * best_rate,
                                       c->success_rate < best_rate
                                           ? "; its similarity averages its successful episodes, which may be the easier ones"
                                           : ""));
      }
    }
    std::vector<std::string> failing;
    for (const std::string& m : paper_methods()) {
      const metrics::AggregateMetrics* a = find(m, u);
      if (a && a->success_rate < 0.5) failing.push_back(fmt::format("{} ({:.0f}%)", m, 100 * a->success_rate));
    }
    if (!failing.empty()) {
      words[u].push_back(fmt::format("**{}**: succeeded in fewer than half of the episodes: {}. The paper reports "
                                  "no failures; similarity and curvature of these rest on few episodes.",
                                  u, fmt::join(failing, ", ")));
    }
  }

  md << "\n## Gains of COADM, (baseline - COADM) / COADM\n\n"
        "| Airframe | Baseline | Similarity measured | paper | Stability (cur_nor) measured | paper |\n"
        "|---|---|---|---|---|---|\n";
  for (const std::string& u : paper_airframes()) {
    const metrics::AggregateMetrics* c = find("coadm", u);
    int agree = 0, compared = 0;
    for (const std::string& m : paper_methods()) {
      if (m == "coadm") continue;
      const metrics::AggregateMetrics* a = find(m, u);
      if (!a) continue;
      const double sim = c && comparable(c->vssim) && comparable(a->vssim) ? gain_pct(a->vssim.mean, c->vssim.mean) : kNaN;
      const double stab = c && comparable(c->curvature_normalized_mean) && comparable(a->curvature_normalized_mean)
                              ? gain_pct(std::abs(a->curvature_normalized_mean.mean),
                                         std::abs(c->curvature_normalized_mean.mean))
                              : kNaN;
      const double ps = paper_similarity_gain_pct(m, u), pt = paper_stability_gain_pct(m, u);
      gains << fmt::format("{},{},{},{},{},{}\n", u, m, csv_num(sim), csv_num(ps), csv_num(stab), csv_num(pt));
      auto pcell = [](double v) { return std::isfinite(v) ? fmt::format("{:+.1f}%", v) : std::string("-"); };
      md << fmt::format("| {} | {} | {} | {} | {} | {} |\n", u, m, pcell(sim), pcell(ps), pcell(stab), pcell(pt));
      for (const auto& [meas, pap] : {std::pair{sim, ps}, std::pair{stab, pt}}) {
        if (std::isfinite(meas) && std::isfinite(pap)) {
          ++compared;
          agree += (meas > 0) == (pap > 0);
        }
      }
    }
    if (compared > 0) {
      words[u].push_back(fmt::format("**{}** (pooled, as the paper computes its gains): {} of {} gains have the "
                                  "paper's sign (COADM better); the paired comparisons above say which differences "
                                  "hold on the same scenarios.",
                                  u, agree, compared));
    }
  }
  md << "\n## Where the measurement agrees with the paper and where it does not\n\n";
  for (const std::string& u : paper_airframes()) {
    for (const std::string& w : words[u]) md << "- " << w << "\n";
  }
  md << "\n## Figures\n\n"
        "Fig. 7-10 of the paper (completion time, extra flight distance, curvature, VSSIM against the obstacle "
        "count, per airframe) are `eval/*.png` of the evaluation harness; its `eval/report.md` has every metric "
        "per obstacle count with success and crash rates by cause.\n\n";
  if (plan.plots) md << "![Table 5](table5.png)\n\n![Gains](gains.png)\n\n";
  md << "Files: `table5.csv`, `gains.csv`, `training.csv`, `eval/episodes.csv` (one row per episode), "
        "`train/<algo>-<airframe>/` (each training run: logs, eval.csv, actor files).\n";
  write_text_atomic(out / "table5.csv", t5.str());
  write_text_atomic(out / "gains.csv", gains.str());
  write_text_atomic(out / "training.csv", training.str());
  if (plan.plots) {
    run_plot_script("plot_paper.py", {plan.out});
  }
  write_text_atomic(out / "paper.md", md.str());
}

}  // namespace coadm::eval
