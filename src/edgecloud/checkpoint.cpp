#include "edgecloud/checkpoint.hpp"

#include <cstring>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "rl/actor_model.hpp"
#include "rl/bundle.hpp"
#include "rl/learn/learner.hpp"
#include "rl/normalizer.hpp"
#include "rl/predict/online.hpp"
#include "rl/replay/dual_replay.hpp"

namespace coadm::edgecloud {

namespace {

constexpr int kCheckpointFormat = 1;

nlohmann::json to_json(const RunCounters& c) {
  return {{"env_steps", c.env_steps}, {"episodes", c.episodes}, {"collected", c.collected},
          {"sampled", c.sampled},     {"uav_decisions", c.uav_decisions},
          {"next_eval", c.next_eval}, {"evals", c.evals},       {"wall_s", c.wall_s},
          {"best_success", c.best_success}, {"best_return", c.best_return}};
}

RunCounters counters_from_json(const nlohmann::json& j, const std::string& origin) {
  RunCounters c;
  try {
    c.env_steps = j.at("env_steps");
    c.episodes = j.at("episodes");
    c.collected = j.at("collected");
    c.sampled = j.at("sampled");
    c.uav_decisions = j.at("uav_decisions");
    c.next_eval = j.at("next_eval");
    c.evals = j.at("evals");
    c.wall_s = j.at("wall_s");
    c.best_success = j.value("best_success", -1.0);  // absent in older checkpoints
    c.best_return = j.value("best_return", -1e300);
  } catch (const nlohmann::json::exception& e) {
    throw UserError(origin + ": checkpoint counters malformed: " + e.what());
  }
  if (c.env_steps < 0 || c.episodes < 0 || c.collected < 0 || c.sampled < 0 || c.uav_decisions < 0 ||
      c.evals < 0 || !(c.wall_s >= 0)) {
    throw UserError(origin + ": checkpoint counters out of range (negative counts or time)");
  }
  return c;
}

// The replay items' shape: what a checkpoint's networks and pool were made for.
nlohmann::json shape_json(const CheckpointParts& p) {
  const rl::SequenceLayout& L = p.layout;
  return {{"format", kCheckpointFormat}, {"obs_dim", L.obs_dim},     {"state_dim", L.state_dim},
          {"n_agents", L.n},             {"hidden", L.hidden},       {"burn_in", L.burn_in},
          {"sequence_length", L.length}, {"airframe", p.airframe}};
}

nlohmann::json predictor_json(const CheckpointParts& p) {
  return p.predictor ? rl::predict::to_json(p.predictor->shape()) : nlohmann::json();
}

}  // namespace

void save_checkpoint(const std::filesystem::path& file, const CheckpointParts& p) {
  COADM_CHECK(p.obs_norm && p.state_norm && p.learner, "save_checkpoint: normalizers and learner required");
  nlohmann::json meta = shape_json(p);
  meta["counters"] = to_json(p.counters);
  meta["obs_normalizer"] = p.obs_norm->to_json();
  meta["state_normalizer"] = p.state_norm->to_json();
  rl::Bundle b;
  b.kind = "checkpoint";
  b.sections["learner"] = p.learner->save();
  if (p.predictor) {
    std::ostringstream out;
    p.predictor->save(out);
    b.sections["predictor"] = out.str();
    meta["predictor"] = predictor_json(p);
  }
  if (p.transport && !p.transport->is_null()) meta["transport"] = *p.transport;
  b.sections["meta"] = meta.dump();
  if (p.replay) b.sections["replay"] = p.replay->save();
  if (p.actor_ema && !p.actor_ema->empty()) {
    b.sections["actor_ema"] = std::string(reinterpret_cast<const char*>(p.actor_ema->data()),
                                          p.actor_ema->size() * sizeof(float));
  }
  b.write(file);
}

RunCounters load_checkpoint(const std::filesystem::path& file, CheckpointParts& p) {
  COADM_CHECK(p.obs_norm && p.state_norm && p.learner, "load_checkpoint: normalizers and learner required");
  const std::string origin = file.string();
  const rl::Bundle b = rl::Bundle::read(file, "checkpoint");
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(b.at("meta", origin));
  } catch (const nlohmann::json::exception& e) {
    throw UserError(origin + ": malformed checkpoint meta: " + e.what());
  }
  if (!meta.is_object()) throw UserError(origin + ": malformed checkpoint meta: not an object");
  const nlohmann::json shape = shape_json(p);
  for (const auto& [key, want] : shape.items()) {
    if (!meta.contains(key) || meta[key] != want) {
      throw UserError(fmt::format("{}: checkpoint has {} = {}, this run has {} (other airframe, "
                                  "sensors, swarm size or network settings)",
                                  origin, key, meta.contains(key) ? meta[key].dump() : "nothing",
                                  want.dump()));
    }
  }
  const RunCounters counters = counters_from_json(meta.value("counters", nlohmann::json()), origin);
  try {
    *p.obs_norm = rl::RunningNormalizer::from_json(meta.at("obs_normalizer"), static_cast<size_t>(p.layout.obs_dim));
    *p.state_norm =
        rl::RunningNormalizer::from_json(meta.at("state_normalizer"), static_cast<size_t>(p.layout.state_dim));
  } catch (const nlohmann::json::exception& e) {
    throw UserError(origin + ": checkpoint normalizers malformed: " + e.what());
  }
  p.learner->load(b.at("learner", origin), origin);
  const nlohmann::json have_predictor = meta.value("predictor", nlohmann::json());
  if (have_predictor != predictor_json(p)) {
    throw UserError(fmt::format("{}: checkpoint has predictor = {}, this run has {} (turn predictor "
                                "on or off, or change its sizes, in a new run)",
                                origin, have_predictor.dump(), predictor_json(p).dump()));
  }
  if (p.predictor) {
    std::istringstream in(b.at("predictor", origin));
    try {
      p.predictor->load(in);
    } catch (const UserError& e) {
      throw UserError(origin + ": " + e.what());
    }
  }
  if (p.replay && b.has("replay")) p.replay->load(b.at("replay", origin), origin);
  if (p.transport) *p.transport = meta.value("transport", nlohmann::json());
  if (p.actor_ema) {
    p.actor_ema->clear();
    if (b.has("actor_ema")) {
      const std::string& raw = b.at("actor_ema", origin);
      const size_t want = rl::ActorModel(p.learner->actor_shape()).parameters().size();
      if (raw.size() != want * sizeof(float)) {
        throw UserError(fmt::format("{}: checkpoint's actor_ema holds {} bytes, the actor has {} parameters",
                                    origin, raw.size(), want));
      }
      p.actor_ema->resize(want);
      std::memcpy(p.actor_ema->data(), raw.data(), raw.size());
    }
  }
  return counters;
}

}  // namespace coadm::edgecloud
