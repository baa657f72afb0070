#include "rl/actor_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.hpp"

namespace coadm::rl {

namespace {
using ConstMap = Eigen::Map<const ActorModel::RowMatrix>;
using Map = Eigen::Map<ActorModel::RowMatrix>;
using ConstRowVec = Eigen::Map<const Eigen::RowVectorXf>;
constexpr int kFormat = 1;
}  // namespace

size_t ActorShape::parameter_count() const {
  const size_t in = static_cast<size_t>(obs_dim + n_agents), h = static_cast<size_t>(hidden),
               a = static_cast<size_t>(action_dim);
  return h * in + h + 2 * (3 * h * h) + 2 * (3 * h) + 2 * a * h + 2 * a;
}

ActorModel::ActorModel(const ActorShape& shape)
    : shape_(shape), params_(shape.parameter_count(), 0.0f),
      normalizer_(static_cast<size_t>(shape.obs_dim)) {
  COADM_CHECK(shape.obs_dim > 0 && shape.n_agents > 0 && shape.hidden > 0 && shape.action_dim > 0,
              "ActorModel: bad shape");
  bind_views();
}

void ActorModel::bind_views() {
  const size_t in = static_cast<size_t>(shape_.obs_dim + shape_.n_agents),
               h = static_cast<size_t>(shape_.hidden), a = static_cast<size_t>(shape_.action_dim);
  const float* p = params_.data();
  w_in_ = p, p += h * in;
  b_in_ = p, p += h;
  w_ih_ = p, p += 3 * h * h;
  w_hh_ = p, p += 3 * h * h;
  b_ih_ = p, p += 3 * h;
  b_hh_ = p, p += 3 * h;
  w_out_ = p, p += 2 * a * h;
  b_out_ = p, p += 2 * a;
  COADM_CHECK(static_cast<size_t>(p - params_.data()) == params_.size(), "ActorModel layout");
}

void ActorModel::set_parameters(std::span<const float> flat) {
  if (flat.size() != params_.size()) {
    throw UserError("actor weights: " + std::to_string(flat.size()) + " floats, the shape needs " +
                    std::to_string(params_.size()));
  }
  std::copy(flat.begin(), flat.end(), params_.begin());
}

void ActorModel::forward(std::span<const float> obs, std::span<const int> agents,
                         std::span<float> hidden, std::span<float> mean,
                         std::span<float> log_std) const {
  const int B = static_cast<int>(agents.size()), od = shape_.obs_dim, n = shape_.n_agents,
            H = shape_.hidden, A = shape_.action_dim;
  COADM_CHECK(obs.size() == static_cast<size_t>(B * od) && hidden.size() == static_cast<size_t>(B * H) &&
                  mean.size() == static_cast<size_t>(B * A) && log_std.size() == mean.size(),
              "ActorModel::forward: buffer sizes");
  if (z_.rows() != B) {
    z_.resize(B, od + n);
    x_.resize(B, H);
    gi_.resize(B, 3 * H);
    gh_.resize(B, 3 * H);
    y_.resize(B, 2 * A);
  }
  // Normalized observation and one-hot id.
  z_.setZero();
  for (int b = 0; b < B; ++b) {
    normalizer_.normalize(obs.subspan(static_cast<size_t>(b * od), static_cast<size_t>(od)),
                          std::span<float>(&z_(b, 0), static_cast<size_t>(od)));
    const int id = agents[static_cast<size_t>(b)];
    COADM_CHECK(id >= 0 && id < n, "ActorModel::forward: agent id out of range");
    z_(b, od + id) = 1.0f;
  }
  const ConstMap w_in(w_in_, H, od + n), w_ih(w_ih_, 3 * H, H), w_hh(w_hh_, 3 * H, H),
      w_out(w_out_, 2 * A, H);
  Map h(hidden.data(), B, H);
  x_.noalias() = z_ * w_in.transpose();
  x_.rowwise() += ConstRowVec(b_in_, H);
  x_ = x_.cwiseMax(0.0f);
  gi_.noalias() = x_ * w_ih.transpose();
  gi_.rowwise() += ConstRowVec(b_ih_, 3 * H);
  gh_.noalias() = h * w_hh.transpose();
  gh_.rowwise() += ConstRowVec(b_hh_, 3 * H);
  for (int b = 0; b < B; ++b) {
    for (int k = 0; k < H; ++k) {
      const float r = 1.0f / (1.0f + std::exp(-(gi_(b, k) + gh_(b, k))));
      const float u = 1.0f / (1.0f + std::exp(-(gi_(b, H + k) + gh_(b, H + k))));
      const float c = std::tanh(gi_(b, 2 * H + k) + r * gh_(b, 2 * H + k));
      h(b, k) = (1.0f - u) * c + u * h(b, k);
    }
  }
  y_.noalias() = h * w_out.transpose();
  y_.rowwise() += ConstRowVec(b_out_, 2 * A);
  for (int b = 0; b < B; ++b) {
    for (int k = 0; k < A; ++k) {
      mean[static_cast<size_t>(b * A + k)] = y_(b, k);
      log_std[static_cast<size_t>(b * A + k)] = std::clamp(y_(b, A + k), -5.0f, 2.0f);
    }
  }
}

void ActorModel::act(std::span<const float> obs, std::span<const int> agents,
                     std::span<float> hidden, std::span<float> action, Rng* rng) const {
  log_std_.resize(action.size());  // no allocation once sized
  forward(obs, agents, hidden, action, log_std_);
  for (size_t k = 0; k < action.size(); ++k) {
    float u = action[k];
    if (rng) u += std::exp(log_std_[k]) * static_cast<float>(rng->normal());
    action[k] = std::tanh(u);
  }
}

Bundle ActorModel::to_bundle() const {
  nlohmann::json meta = {{"format", kFormat},
                         {"obs_dim", shape_.obs_dim},
                         {"n_agents", shape_.n_agents},
                         {"hidden", shape_.hidden},
                         {"action_dim", shape_.action_dim},
                         {"airframe", airframe},
                         {"version", version},
                         {"normalizer", normalizer_.to_json()},
                         {"info", info}};
  Bundle b;
  b.kind = "actor";
  b.sections["meta"] = meta.dump();
  std::string w(params_.size() * sizeof(float), '\0');
  std::memcpy(w.data(), params_.data(), w.size());
  b.sections["weights"] = std::move(w);
  return b;
}

ActorModel ActorModel::from_bundle(const Bundle& b, const std::string& origin) {
  if (b.kind != "actor") throw UserError(origin + ": is a '" + b.kind + "' file, expected an actor");
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(b.at("meta", origin));
    if (meta.at("format").get<int>() != kFormat) {
      throw UserError(origin + ": actor format " + meta.at("format").dump() + ", expected " +
                      std::to_string(kFormat));
    }
    ActorShape s;
    s.obs_dim = meta.at("obs_dim").get<int>();
    s.n_agents = meta.at("n_agents").get<int>();
    s.hidden = meta.at("hidden").get<int>();
    s.action_dim = meta.at("action_dim").get<int>();
    if (s.obs_dim <= 0 || s.n_agents <= 0 || s.hidden <= 0 || s.action_dim != sim::kActionDim) {
      throw UserError(origin + ": actor meta has an impossible shape");
    }
    ActorModel m(s);
    m.airframe = meta.at("airframe").get<std::string>();
    m.version = meta.value("version", uint64_t{0});
    m.info = meta.value("info", nlohmann::json::object());
    m.normalizer_ = RunningNormalizer::from_json(meta.at("normalizer"), static_cast<size_t>(s.obs_dim));
    const std::string& w = b.at("weights", origin);
    if (w.size() != m.params_.size() * sizeof(float)) {
      throw UserError(origin + ": actor weights have " + std::to_string(w.size() / sizeof(float)) +
                      " floats, the shape in its meta needs " + std::to_string(m.params_.size()));
    }
    std::memcpy(m.params_.data(), w.data(), w.size());
    return m;
  } catch (const nlohmann::json::exception& e) {
    throw UserError(origin + ": malformed actor meta: " + e.what());
  }
}

ActorModel ActorModel::load(const std::filesystem::path& path) {
  return from_bundle(Bundle::read(path, "actor"), path.string());
}

ActorPolicy::ActorPolicy(ActorModel model, bool stochastic, uint64_t seed)
    : model_(std::move(model)), stochastic_(stochastic), rng_(seed) {}

void ActorPolicy::configure(const sim::PolicySpec& spec) {
  sim::Policy::configure(spec);
  const ActorShape& s = model_.shape();
  if (spec.obs_dim != s.obs_dim) {
    throw UserError("coadm policy: the actor was trained on observations of " +
                    std::to_string(s.obs_dim) + " floats, this world gives " +
                    std::to_string(spec.obs_dim) + " (other sensor or neighbour settings)");
  }
  if (spec.n_uav > s.n_agents) {
    throw UserError("coadm policy: the actor knows " + std::to_string(s.n_agents) +
                    " agent ids, this world flies " + std::to_string(spec.n_uav) + " UAVs");
  }
  if (model_.airframe != sim::to_string(spec.airframe)) {
    throw UserError("coadm policy: the actor was trained for the " + model_.airframe +
                    ", this world flies the " + sim::to_string(spec.airframe));
  }
}

void ActorPolicy::act(const sim::Observation& obs, std::span<float> recurrent,
                      std::span<float> action) {
  const int id = obs.view.uav;
  model_.act(obs.features, std::span<const int>(&id, 1), recurrent, action,
             stochastic_ ? &rng_ : nullptr);
}

std::unique_ptr<sim::Policy> load_actor_policy(const std::string& path, sim::AirframeType airframe) {
  ActorModel m = ActorModel::load(path);
  if (m.airframe != sim::to_string(airframe)) {
    throw UserError(path + ": actor trained for the " + m.airframe + ", requested for the " +
                    sim::to_string(airframe));
  }
  return std::make_unique<ActorPolicy>(std::move(m));
}

}  // namespace coadm::rl
