#include "rl/train_config.hpp"

#include <algorithm>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.hpp"
#include "core/yaml.hpp"
#include "rl/predict/predicted_reward.hpp"

namespace coadm::rl {

const char* to_string(Preset p) {
  switch (p) {
    case Preset::kPaper: return "paper";
    case Preset::kDemo: return "demo";
    case Preset::kSmoke: return "smoke";
  }
  return "?";
}

Preset preset_from_string(const std::string& s) {
  if (s == "paper") return Preset::kPaper;
  if (s == "demo") return Preset::kDemo;
  if (s == "smoke") return Preset::kSmoke;
  throw UserError("unknown preset '" + s + "' (expected paper, demo or smoke)");
}

void apply_preset(TrainConfig& c, Preset p) {
  switch (p) {
    case Preset::kPaper: break;
    case Preset::kDemo:
      // Ten minutes of wall time (a world-decision budget would take very
      // different times on different machines).
      c.episodes = 1000000;
      c.stepsize = 100000000;
      if (c.max_minutes <= 0) c.max_minutes = 10;
      // The pools are not shrunk: a pool of 20,000 decisions (about a minute
      // of collection) kept the learner near its latest data and slowed it
      // (docs/results/planner-free.md section 11).
      c.eval_every = 100000;
      // A short budget has few updates: the targets must follow faster than
      // Table 4's tau = 0.001 (horizon 1 / tau updates) or nothing is learned.
      c.net_update_rate = std::max(c.net_update_rate, 0.005);
      break;
    case Preset::kSmoke:
      c.episodes = 20;
      c.stepsize = 600;
      c.safety_buffer = 2000;
      c.danger_buffer = 2000;
      c.batch_size = 64;
      c.learning_starts = 200;
      c.random_steps = 100;
      c.eval_every = 0;
      c.eval_episodes = 2;
      c.demo_steps = std::min<int64_t>(c.demo_steps, 200);
      c.bc_pretrain_updates = std::min<int64_t>(c.bc_pretrain_updates, 5);
      c.net_update_rate = std::max(c.net_update_rate, 0.005);
      c.predictor_buffer = std::min(c.predictor_buffer, 512);
      c.predictor_batch = std::min(c.predictor_batch, 16);
      break;
  }
}

std::string method_name(const TrainConfig& c) { return c.expert == "none" ? c.algo : c.algo + "-bc"; }

const std::vector<std::string>& algorithms() {
  static const std::vector<std::string> a = {"coadm", "qmix", "ma2d3qn", "matd3", "maddpg"};
  return a;
}

void check_algorithm(const std::string& algo) {
  const auto& a = algorithms();
  if (std::find(a.begin(), a.end(), algo) == a.end()) {
    throw UserError(fmt::format("unknown algorithm '{}' (expected {})", algo, fmt::join(a, ", ")));
  }
}

std::string default_train_config(const std::string& algo) {
  check_algorithm(algo);
  return find_project_file("configs/train/" + algo + ".yaml");
}

std::string find_project_file(const std::string& rel) {
  for (const std::filesystem::path& root : {std::filesystem::path("."), std::filesystem::path(COADM_SOURCE_ROOT)}) {
    if (std::filesystem::is_regular_file(root / rel)) return (root / rel).lexically_normal().string();
  }
  throw UserError(rel + " is not in the working directory or " + COADM_SOURCE_ROOT +
                  " (run from the repository root or name the file)");
}

bool is_value_based(const std::string& algo) { return algo == "qmix" || algo == "ma2d3qn"; }

double learning_rate_scale_at(const TrainConfig& c, int64_t env_steps) {
  if (c.lr_decay_steps <= 0 || env_steps <= c.lr_decay_from) return 1.0;
  const double f = std::min(1.0, static_cast<double>(env_steps - c.lr_decay_from) /
                                     static_cast<double>(c.lr_decay_steps));
  return 1.0 + (c.lr_final_scale - 1.0) * f;
}

namespace {

bool is_config_path(const std::string& s) { return s.ends_with(".yaml") || s.ends_with(".yml"); }

// A relative path named in `file` as the working directory sees it: kept when
// it exists from here, else taken relative to the file.
std::string relative_to(const std::string& file, const std::string& p) {
  if (!is_config_path(p) || std::filesystem::path(p).is_absolute() || std::filesystem::exists(p)) return p;
  return (std::filesystem::path(file).parent_path() / p).lexically_normal().string();
}

void resolve_paths(const std::string& file, YAML::Node map) {
  for (const char* key : {"airframe", "scenario", "base"}) {
    if (map[key] && map[key].IsScalar()) map[key] = relative_to(file, map[key].as<std::string>());
  }
}

// One file of a chain of bases: its own map, paths resolved, its
// per_airframe blocks checked.
struct Layer {
  std::string file;
  YAML::Node own;
};

// `file` and then its bases, the file first. Layers are only ever appended:
// a YAML::Node assigned to (as vector::insert would shift them) rebinds the
// node it refers to, not the handle.
void collect_layers(const std::string& file, std::vector<Layer>& layers) {
  for (const Layer& l : layers) {
    if (l.file == file) throw ConfigError(file, "base", file, "a base cycle (the file is its own base)");
  }
  const YamlMap m = YamlMap::load(file);  // syntax, duplicate keys
  YAML::Node own = YAML::Clone(m.node());
  resolve_paths(file, own);
  if (own["per_airframe"]) {
    if (!own["per_airframe"].IsMap()) throw ConfigError(file, "per_airframe", "", "expected a map of airframe types");
    for (auto kv : own["per_airframe"]) {
      const std::string type = kv.first.as<std::string>();
      try {
        sim::airframe_type_from_string(type);
      } catch (const UserError&) {
        throw ConfigError(file, "per_airframe." + type, "", "expected multirotor or fixedwing");
      }
      if (!kv.second.IsMap()) throw ConfigError(file, "per_airframe." + type, "", "expected a map of keys");
      for (auto entry : kv.second) {
        const std::string key = entry.first.as<std::string>();
        if (key == "base" || key == "per_airframe") {
          throw ConfigError(file, "per_airframe." + type + "." + key, "", "not allowed inside an airframe's block");
        }
      }
      resolve_paths(file, kv.second);
    }
  }
  layers.push_back(Layer{file, own});
  if (own["base"]) {
    if (!own["base"].IsScalar()) throw ConfigError(file, "base", "", "expected a training YAML file");
    collect_layers(own["base"].as<std::string>(), layers);
  }
}

// The airframe type a name or airframe YAML names.
std::string airframe_type_of(const std::string& file, const std::string& airframe) {
  try {
    if (sim::is_yaml_path(airframe)) return sim::to_string(sim::load_airframe(airframe).type);
    return sim::to_string(sim::airframe_type_from_string(airframe));
  } catch (const ConfigError&) {
    throw;
  } catch (const UserError& e) {
    throw ConfigError(file, "airframe", airframe, e.what());
  }
}

// The file as one map for airframe `uav` (empty: the file's). The airframe
// is uav, else the last `airframe:` along the chain of bases (default
// multirotor); its type picks every file's per_airframe block. Keys layer
// base first: each file's own keys, then its block for the type, so a file
// overrides everything its base says. When the airframe is a name, the last
// block that names an airframe file of that type supplies it.
YAML::Node recipe_node_of(const std::string& file, const std::string& uav);

// The layering reads the files' raw nodes: a value of another kind where a
// name belongs (`base: [a]`, `airframe: {x: 1}`, a complex key) is refused
// with the file named, not left to yaml-cpp's conversion error.
YAML::Node recipe_node(const std::string& file, const std::string& uav) {
  try {
    return recipe_node_of(file, uav);
  } catch (const YAML::Exception& e) {
    throw ConfigError(file, "(layers)", "", std::string("base, airframe, per_airframe and every key must be "
                                                        "plain names: ") + e.what());
  }
}

YAML::Node recipe_node_of(const std::string& file, const std::string& uav) {
  std::vector<Layer> chain;
  collect_layers(file, chain);
  std::vector<const Layer*> layers;  // the first base first
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) layers.push_back(&*it);
  std::string chosen = "multirotor", origin = file;
  for (const Layer* l : layers) {
    if (l->own["airframe"]) chosen = l->own["airframe"].as<std::string>(), origin = l->file;
  }
  if (!uav.empty()) chosen = uav, origin = "--uav";
  const std::string type = airframe_type_of(origin, chosen);
  YAML::Node node(YAML::NodeType::Map);
  std::string block_airframe;
  for (const Layer* lp : layers) {
    const Layer& l = *lp;
    const bool last = lp == layers.back();
    for (auto kv : l.own) {
      const std::string key = kv.first.as<std::string>();
      if (key == "base" || key == "per_airframe" || key == "airframe" || (key == "description" && !last)) continue;
      node[key] = YAML::Clone(kv.second);
    }
    if (l.own["per_airframe"] && l.own["per_airframe"][type]) {
      for (auto kv : l.own["per_airframe"][type]) {
        const std::string key = kv.first.as<std::string>();
        if (key == "airframe") {
          block_airframe = kv.second.as<std::string>();
        } else if (key != "description" || last) {
          node[key] = YAML::Clone(kv.second);
        }
      }
    }
  }
  if (!sim::is_yaml_path(chosen) && !block_airframe.empty()) {
    if (airframe_type_of(file, block_airframe) != type) {
      throw ConfigError(file, "per_airframe." + type + ".airframe", block_airframe,
                        "names an airframe of another type");
    }
    chosen = block_airframe;
  }
  node["airframe"] = chosen;
  return node;
}

}  // namespace

std::string resolved_train_yaml(const std::string& file, const std::string& uav) {
  YAML::Emitter out;
  out << recipe_node(file, uav);
  return out.c_str();
}

TrainConfig load_train_config(const std::string& file, Preset preset, const std::string& uav) {
  YamlMap m(recipe_node(file, uav), file, "");
  TrainConfig c;
  c.source = file;
  m.get("algo", c.algo);
  try {
    check_algorithm(c.algo);
  } catch (const UserError& e) {
    throw ConfigError(file, "algo", c.algo, e.what());
  }
  m.get("actor_learning_rate", c.actor_learning_rate, Range{1e-7, 1.0});
  m.get("critic_learning_rate", c.critic_learning_rate, Range{1e-7, 1.0});
  m.get("alpha_learning_rate", c.alpha_learning_rate, Range{1e-7, 1.0});
  m.get("agent_num", c.agent_num, Range{1, 64});
  m.get("safety_buffer", c.safety_buffer, Range{1, 1e8});
  m.get("danger_buffer", c.danger_buffer, Range{0, 1e8});
  m.get("network_noise", c.network_noise, NonNegative{});
  m.get("policy_sampling", c.policy_sampling);
  m.get("rnn_hidden_dim", c.rnn_hidden_dim, Range{1, 4096});
  m.get("qmix_hidden_dim", c.qmix_hidden_dim, Range{1, 4096});
  m.get("gamma", c.gamma, Range{0.0, 1.0});
  m.get("n_step", c.n_step, Range{1, 1000});
  m.get("entropy", c.entropy, Positive{});
  double episodes = static_cast<double>(c.episodes), steps = static_cast<double>(c.stepsize);
  m.get("episodes", episodes, Range{1, 1e12});
  m.get("stepsize", steps, Range{1, 1e15});
  c.episodes = static_cast<int64_t>(episodes);
  c.stepsize = static_cast<int64_t>(steps);
  m.get("net_update_rate", c.net_update_rate, Range{1e-9, 1.0});
  m.get("simulation_stepsize", c.simulation_stepsize, Range{1e-4, 0.1});
  m.get("critic_hidden_dim", c.critic_hidden_dim, Range{1, 4096});
  m.get("batch_size", c.batch_size, Range{1, 1e6});
  m.get("sequence_length", c.sequence_length, Range{1, 1000});
  m.get("burn_in", c.burn_in, Range{0, 1000});
  m.get("danger_share", c.danger_share, Range{0.0, 1.0});
  m.get("num_envs", c.num_envs, Range{1, 4096});
  m.get("threads", c.threads, Range{1, 256});
  m.get("seed", c.seed);
  m.get("replay_ratio", c.replay_ratio, Positive{});
  double ls = static_cast<double>(c.learning_starts), rs = static_cast<double>(c.random_steps),
         ee = static_cast<double>(c.eval_every);
  m.get("learning_starts", ls, Range{0, 1e12});
  m.get("random_steps", rs, Range{0, 1e12});
  m.get("eval_every", ee, Range{0, 1e12});
  c.learning_starts = static_cast<int64_t>(ls);
  c.random_steps = static_cast<int64_t>(rs);
  c.eval_every = static_cast<int64_t>(ee);
  auto get_count = [&](const char* key, int64_t& v) {
    double d = static_cast<double>(v);
    m.get(key, d, Range{0, 1e15});
    v = static_cast<int64_t>(d);
  };
  get_count("noise_decay_steps", c.noise_decay_steps);
  m.get("curriculum_obstacles", c.curriculum_obstacles, Range{-1, 100000});
  get_count("curriculum_steps", c.curriculum_steps);
  get_count("demo_steps", c.demo_steps);
  get_count("expert_share_decay_steps", c.expert_share_decay_steps);
  m.get("expert_share", c.expert_share, Range{0.0, 1.0});
  get_count("bc_decay_steps", c.bc_decay_steps);
  get_count("lr_decay_from", c.lr_decay_from);
  get_count("lr_decay_steps", c.lr_decay_steps);
  m.get("lr_final_scale", c.lr_final_scale, Range{0.0, 1.0});
  get_count("bc_pretrain_updates", c.bc_pretrain_updates);
  m.get("expert", c.expert);
  if (c.expert != "none" && c.expert != "apfcp" && c.expert != "appatt" && c.expert != "orca" &&
      c.expert != "pico") {
    throw ConfigError(file, "expert", c.expert, "expected none, apfcp, appatt, orca or pico");
  }
  m.get("bc_weight", c.bc_weight, NonNegative{});
  m.get("bc_final_weight", c.bc_final_weight, NonNegative{});
  m.get("team_reward", c.team_reward);
  if (c.team_reward != "sum" && c.team_reward != "mean") {
    throw ConfigError(file, "team_reward", c.team_reward, "expected sum (the paper) or mean");
  }
  const bool needs_expert = c.demo_steps > 0 || c.expert_share > 0 || c.bc_weight > 0 ||
                            c.bc_final_weight > 0 || c.bc_pretrain_updates > 0;
  if (needs_expert && c.expert == "none") {
    throw ConfigError(file, "expert", c.expert,
                      "demo_steps, expert_share, bc_weight and bc_pretrain_updates need an expert planner "
                      "(apfcp, appatt, orca or pico)");
  }
  m.get("actor_ema", c.actor_ema, Range{0.0, 0.99999});
  m.get("publish_every", c.publish_every, Range{1, 1e9});
  m.get("eval_episodes", c.eval_episodes, Range{1, 1e6});
  m.get("checkpoint_every_s", c.checkpoint_every_s, Positive{});
  m.get("log_every_s", c.log_every_s, Positive{});
  m.get("target_entropy", c.target_entropy, Range{-1e3, 1e3});
  m.get("reward_scale", c.reward_scale, Positive{});
  m.get("grad_clip", c.grad_clip, Positive{});
  m.get("device", c.device);
  if (c.device != "cpu" && c.device != "cuda" && c.device != "auto") {
    throw ConfigError(file, "device", c.device, "expected cpu, cuda or auto");
  }
  m.get("learner_threads", c.learner_threads, Range{1, 256});
  m.get("dual_pool", c.dual_pool);
  m.get("credit_weight", c.credit_weight, NonNegative{});
  m.get("credit_rho", c.credit_rho, Positive{});
  m.get("predictor", c.predictor);
  m.get("predictor_window", c.predictor_window, Range{1, 64});
  m.get("predictor_horizon", c.predictor_horizon, Range{1, 64});
  m.get("predictor_gcn_hidden", c.predictor_gcn_hidden, Range{1, 1024});
  m.get("predictor_lstm_hidden", c.predictor_lstm_hidden, Range{1, 1024});
  m.get("predictor_learning_rate", c.predictor_learning_rate, Range{1e-7, 1.0});
  m.get("predictor_buffer", c.predictor_buffer, Range{1, 1e7});
  m.get("predictor_batch", c.predictor_batch, Range{1, 1e5});
  m.get("predictor_every", c.predictor_every, Range{1, 1e6});
  m.get("predictor_reward", c.predictor_reward);
  try {
    predict::reward_mode_from_string(c.predictor_reward);
  } catch (const UserError& e) {
    throw ConfigError(file, "predictor_reward", c.predictor_reward, e.what());
  }
  m.get("predictor_reward_blend", c.predictor_reward_blend, Range{0.0, 1.0});
  m.get("predictor_embedding", c.predictor_embedding);
  m.get("epsilon_start", c.epsilon_start, Range{0.0, 1.0});
  m.get("epsilon_final", c.epsilon_final, Range{0.0, 1.0});
  get_count("epsilon_decay_steps", c.epsilon_decay_steps);
  m.get("policy_noise", c.policy_noise, NonNegative{});
  m.get("noise_clip", c.noise_clip, NonNegative{});
  m.get("policy_delay", c.policy_delay, Range{1, 1000});
  m.get("action_l2", c.action_l2, NonNegative{});
  m.get("prioritized_replay", c.prioritized_replay);
  m.get("save_replay", c.save_replay);
  m.get("max_minutes", c.max_minutes, NonNegative{});
  m.get("airframe", c.airframe);
  m.get("scenario", c.scenario);
  std::string description;
  m.get("description", description);
  m.finish();
  // The evaluation period is not a budget: a file that names it keeps it
  // under every preset.
  const int64_t eval_every = c.eval_every;
  apply_preset(c, preset);
  if (m.has("eval_every") && preset != Preset::kSmoke) c.eval_every = eval_every;
  return c;
}

const std::vector<std::string>& paper_parts() {
  static const std::vector<std::string> parts = {"predictor", "credit", "dual-pool"};
  return parts;
}

const std::vector<std::string>& lever_parts() {
  static const std::vector<std::string> parts = {"curriculum", "noise-schedule", "team-mean", "n-step",
                                                 "weight-average"};
  return parts;
}

const std::vector<std::string>& ablation_parts() {
  static const std::vector<std::string> parts = [] {
    std::vector<std::string> v = paper_parts();
    v.insert(v.end(), lever_parts().begin(), lever_parts().end());
    return v;
  }();
  return parts;
}

void apply_ablation(TrainConfig& c, const std::vector<std::string>& parts) {
  for (const std::string& p : parts) {
    const auto& known = ablation_parts();
    if (std::find(known.begin(), known.end(), p) == known.end()) {
      throw UserError(fmt::format("--ablate: unknown part '{}' (expected {})", p, fmt::join(known, ", ")));
    }
    if (std::find(c.ablated.begin(), c.ablated.end(), p) != c.ablated.end()) {
      throw UserError(fmt::format("--ablate: '{}' named twice", p));
    }
    if (p == "predictor") c.predictor = false;
    if (p == "credit") c.credit_weight = 0.0;
    if (p == "dual-pool") {
      // One pool holding what the two held: the arm removes the split by
      // danger, not half the memory (pool size is a strong lever of its own).
      c.dual_pool = false;
      c.safety_buffer += c.danger_buffer;
    }
    if (p == "curriculum") c.curriculum_steps = 0;
    if (p == "noise-schedule") {  // Table 4's network noise as it is: 0.8, constant
      c.network_noise = 0.8;
      c.noise_decay_steps = 0;
    }
    if (p == "team-mean") c.team_reward = "sum";  // the paper's Eq. 7
    if (p == "n-step") c.n_step = 1;
    if (p == "weight-average") c.actor_ema = 0.0;
    c.ablated.push_back(p);
  }
}

void validate(const TrainConfig& t, const sim::WorldConfig& w) {
  check_algorithm(t.algo);
  if (t.algo != "coadm") {
    // The baselines learn from the world as it is: no expert, no prediction network.
    if (t.expert != "none") {
      throw ConfigError(t.source, "expert", t.expert, t.algo + " trains without an expert (none)");
    }
    if (t.predictor) {
      throw ConfigError(t.source, "predictor", "true",
                        "the prediction network is COADM's (section 5); " + t.algo + " trains without it");
    }
  }
  if (is_value_based(t.algo) && t.network_noise > 0) {
    throw ConfigError(t.source, "network_noise", fmt::format("{}", t.network_noise),
                      t.algo + " explores epsilon-greedily over its discrete actions; set network_noise: 0");
  }
  if (t.agent_num != w.episode.n_uav) {
    throw ConfigError(t.source, "agent_num", std::to_string(t.agent_num),
                      fmt::format("must equal the world's episode.n_uav = {}", w.episode.n_uav));
  }
  if (std::abs(t.simulation_stepsize - w.episode.sim_dt_s) > 1e-12) {
    throw ConfigError(t.source, "simulation_stepsize", fmt::format("{}", t.simulation_stepsize),
                      fmt::format("must equal the world's episode.sim_dt_s = {}", w.episode.sim_dt_s));
  }
  if (t.n_step > t.sequence_length) {
    throw ConfigError(t.source, "n_step", std::to_string(t.n_step),
                      fmt::format("must be at most sequence_length = {} (the targets stay inside a sequence)",
                                  t.sequence_length));
  }
  if (t.batch_size < t.sequence_length) {
    throw ConfigError(t.source, "batch_size", std::to_string(t.batch_size),
                      fmt::format("must be at least sequence_length = {} (a batch holds whole sequences)",
                                  t.sequence_length));
  }
  if (t.safety_buffer < t.sequence_length || (t.dual_pool && t.danger_buffer < t.sequence_length)) {
    throw ConfigError(t.source, "safety_buffer", std::to_string(t.safety_buffer),
                      "pools must hold at least one sequence (sequence_length transitions)");
  }
}

}  // namespace coadm::rl
