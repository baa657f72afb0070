#include "rl/actor_model.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <iterator>

#include "core/error.hpp"
#include "rl/discrete_actions.hpp"

namespace coadm::rl {

namespace {
constexpr int kFormat = 1;

// The linear layers, y = b + x wt for B rows: x is B x K, wt K x N row-major
// (the transposed torch weight), y B x N. Every output is summed as
//     b[j] + x[0] wt[0][j] + x[1] wt[1][j] + ... + x[K-1] wt[K-1][j]
// in that order, one lane per output: multiplies and adds lane by lane (on
// x86-64 never fused: neither kernel enables FMA), so the result is the same
// bits whatever the batch size, the tiling or the vector width (4 floats
// with SSE, 8 with AVX2).
// (Plain typedefs: g++ drops vector_size on a dependent alias template.)
typedef float Vec4 __attribute__((vector_size(16)));
typedef float Vec8 __attribute__((vector_size(32)));

// Outputs j0 .. j0 + C*W - 1 of R rows; the R x C accumulators stay in
// registers and each weight vector is loaded once for the R rows.
template <class V, int R, int C>
[[gnu::always_inline]] inline void tile(const float* x, size_t K, const float* wt, const float* b,
                                        size_t N, float* y, size_t j0) {
  constexpr size_t W = sizeof(V) / sizeof(float);
  V acc[R][C];
  for (int c = 0; c < C; ++c) {
    V bias;
    std::memcpy(&bias, b + j0 + c * W, sizeof bias);
    for (int r = 0; r < R; ++r) acc[r][c] = bias;
  }
  const float* w = wt + j0;
  for (size_t k = 0; k < K; ++k, w += N) {
    float xs[R];
    for (int r = 0; r < R; ++r) xs[r] = x[static_cast<size_t>(r) * K + k];
    for (int c = 0; c < C; ++c) {
      V wv;
      std::memcpy(&wv, w + c * W, sizeof wv);
      for (int r = 0; r < R; ++r) acc[r][c] += xs[r] * wv;
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int c = 0; c < C; ++c) {
      std::memcpy(y + static_cast<size_t>(r) * N + j0 + c * W, &acc[r][c], sizeof(V));
    }
  }
}

// All outputs of R rows: wide tiles (enough independent sums to hide the
// add latency), then one-vector tiles, then scalar outputs.
template <class V, int R, int C>
[[gnu::always_inline]] inline void rows(const float* x, size_t K, const float* wt, const float* b,
                                        size_t N, float* y) {
  constexpr size_t W = sizeof(V) / sizeof(float);
  size_t j0 = 0;
  for (; j0 + C * W <= N; j0 += C * W) tile<V, R, C>(x, K, wt, b, N, y, j0);
  for (; j0 + W <= N; j0 += W) tile<V, R, 1>(x, K, wt, b, N, y, j0);
  for (; j0 < N; ++j0) {
    for (int r = 0; r < R; ++r) {
      float a = b[j0];
      for (size_t k = 0; k < K; ++k) a += x[static_cast<size_t>(r) * K + k] * wt[k * N + j0];
      y[static_cast<size_t>(r) * N + j0] = a;
    }
  }
}

template <class V>
[[gnu::always_inline]] inline void linear_impl(const float* x, size_t B, size_t K, const float* wt,
                                               const float* b, size_t N, float* y) {
  size_t r = 0;
  for (; r + 4 <= B; r += 4) rows<V, 4, 2>(x + r * K, K, wt, b, N, y + r * N);
  switch (B - r) {
    case 3: rows<V, 3, 2>(x + r * K, K, wt, b, N, y + r * N); break;
    case 2: rows<V, 2, 4>(x + r * K, K, wt, b, N, y + r * N); break;
    case 1: rows<V, 1, 4>(x + r * K, K, wt, b, N, y + r * N); break;
    default: break;
  }
}

using LinearFn = void (*)(const float*, size_t, size_t, const float*, const float*, size_t, float*);

void linear_portable(const float* x, size_t B, size_t K, const float* wt, const float* b, size_t N,
                     float* y) {
  linear_impl<Vec4>(x, B, K, wt, b, N, y);
}

#if defined(__GNUC__) && defined(__x86_64__)
#define COADM_ACTOR_AVX2 1
// AVX2 without FMA: the same lane-wise multiply and add, 8 lanes wide.
__attribute__((target("avx2"))) void linear_avx2(const float* x, size_t B, size_t K, const float* wt,
                                                 const float* b, size_t N, float* y) {
  linear_impl<Vec8>(x, B, K, wt, b, N, y);
}
bool has_avx2() {
  __builtin_cpu_init();  // may run before main (a static initializer's first forward)
  return __builtin_cpu_supports("avx2") != 0;
}
#endif
bool always() { return true; }

struct Kernel {
  const char* name;
  LinearFn fn;
  bool (*supported)();
};
const Kernel kKernels[] = {
#ifdef COADM_ACTOR_AVX2
    {"avx2", linear_avx2, has_avx2},
#endif
    {"portable", linear_portable, always},
};

// The kernel in use: the first the CPU supports, unless use_kernel chose.
std::atomic<const Kernel*>& current_kernel() {
  static std::atomic<const Kernel*> k{[] {
    for (const Kernel& c : kKernels) {
      if (c.supported()) return &c;
    }
    return &kKernels[std::size(kKernels) - 1];
  }()};
  return k;
}

void linear(const float* x, size_t B, size_t K, const float* wt, const float* b, size_t N, float* y) {
  current_kernel().load(std::memory_order_relaxed)->fn(x, B, K, wt, b, N, y);
}

// dst (cols x rows, row-major) = transpose of src (rows x cols, row-major).
void transpose_into(const float* src, size_t rows, size_t cols, float* dst) {
  for (size_t i = 0; i < rows; ++i) {
    for (size_t j = 0; j < cols; ++j) dst[j * rows + i] = src[i * cols + j];
  }
}

}  // namespace

const char* ActorModel::kernel() { return current_kernel().load()->name; }

bool ActorModel::use_kernel(const std::string& name) {
  for (const Kernel& c : kKernels) {
    if (name == c.name && c.supported()) {
      current_kernel().store(&c);
      return true;
    }
  }
  return false;
}

std::vector<std::string> ActorModel::kernels() {
  std::vector<std::string> out;
  for (const Kernel& c : kKernels) {
    if (c.supported()) out.emplace_back(c.name);
  }
  return out;
}

size_t ActorShape::parameter_count() const {
  const size_t in = static_cast<size_t>(obs_dim + n_agents), h = static_cast<size_t>(hidden),
               o = static_cast<size_t>(out_dim());
  return h * in + h + 2 * (3 * h * h) + 2 * (3 * h) + o * h + o;
}

ActorModel::Layout ActorModel::layout_of(const ActorShape& s) {
  const size_t in = static_cast<size_t>(s.obs_dim + s.n_agents), h = static_cast<size_t>(s.hidden),
               o = static_cast<size_t>(s.out_dim());
  Layout L;
  // params_: torch order (weights are read only by pack()).
  L.b_in = h * in;
  L.b_ih = L.b_in + h + 2 * (3 * h * h);
  L.b_hh = L.b_ih + 3 * h;
  L.b_out = L.b_hh + 3 * h + o * h;
  L.params = L.b_out + o;
  // packed_: the transposed weights.
  L.wt_in = 0;
  L.wt_ih = in * h;
  L.wt_hh = L.wt_ih + h * 3 * h;
  L.wt_out = L.wt_hh + h * 3 * h;
  L.packed = L.wt_out + h * o;
  return L;
}

ActorModel::ActorModel(const ActorShape& shape)
    : shape_(shape), layout_(layout_of(shape)), params_(shape.parameter_count(), 0.0f),
      normalizer_(static_cast<size_t>(shape.obs_dim)) {
  COADM_CHECK(shape.obs_dim > 0 && shape.n_agents > 0 && shape.hidden > 0 && shape.action_dim > 0 &&
                  shape.q_actions >= 0,
              "ActorModel: bad shape");
  COADM_CHECK(layout_.params == params_.size(), "ActorModel layout");
  pack();
}

void ActorModel::pack() {
  const size_t in = static_cast<size_t>(shape_.obs_dim + shape_.n_agents),
               h = static_cast<size_t>(shape_.hidden), o = static_cast<size_t>(shape_.out_dim());
  packed_.resize(layout_.packed);
  const float* p = params_.data();
  transpose_into(p, h, in, packed_.data() + layout_.wt_in);                     // encoder.weight
  transpose_into(p + layout_.b_in + h, 3 * h, h, packed_.data() + layout_.wt_ih);  // gru.weight_ih
  transpose_into(p + layout_.b_in + h + 3 * h * h, 3 * h, h,
                 packed_.data() + layout_.wt_hh);                                 // gru.weight_hh
  transpose_into(p + layout_.b_hh + 3 * h, o, h, packed_.data() + layout_.wt_out);  // out.weight
}

void ActorModel::set_parameters(std::span<const float> flat) {
  if (flat.size() != params_.size()) {
    throw UserError("actor weights: " + std::to_string(flat.size()) + " floats, the shape needs " +
                    std::to_string(params_.size()));
  }
  std::copy(flat.begin(), flat.end(), params_.begin());
  pack();
}

void ActorModel::trunk(std::span<const float> obs, std::span<const int> agents,
                       std::span<float> hidden) const {
  const size_t B = agents.size(), od = static_cast<size_t>(shape_.obs_dim),
               n = static_cast<size_t>(shape_.n_agents), H = static_cast<size_t>(shape_.hidden),
               O = static_cast<size_t>(shape_.out_dim()), in = od + n;
  COADM_CHECK(obs.size() == B * od && hidden.size() == B * H, "ActorModel::forward: buffer sizes");
  COADM_CHECK(params_.size() == layout_.params && packed_.size() == layout_.packed && params_.size() > 0,
              "ActorModel::forward: model without parameters (moved from?)");
  // Scratch: resize never reallocates once grown to this batch size.
  z_.resize(B * in);
  x_.resize(B * H);
  gi_.resize(B * 3 * H);
  gh_.resize(B * 3 * H);
  y_.resize(B * O);
  // Normalized observation and one-hot id.
  std::fill(z_.begin(), z_.end(), 0.0f);
  for (size_t b = 0; b < B; ++b) {
    normalizer_.normalize(obs.subspan(b * od, od), std::span<float>(z_.data() + b * in, od));
    const int id = agents[b];
    COADM_CHECK(id >= 0 && static_cast<size_t>(id) < n, "ActorModel::forward: agent id out of range");
    z_[b * in + od + static_cast<size_t>(id)] = 1.0f;
  }
  const float* p = params_.data();
  const float* wt = packed_.data();
  linear(z_.data(), B, in, wt + layout_.wt_in, p + layout_.b_in, H, x_.data());
  for (float& v : x_) v = v < 0.0f ? 0.0f : v;  // relu (NaN stays NaN, as in torch)
  linear(x_.data(), B, H, wt + layout_.wt_ih, p + layout_.b_ih, 3 * H, gi_.data());
  linear(hidden.data(), B, H, wt + layout_.wt_hh, p + layout_.b_hh, 3 * H, gh_.data());
  for (size_t b = 0; b < B; ++b) {
    const float* gi = gi_.data() + b * 3 * H;
    const float* gh = gh_.data() + b * 3 * H;
    float* h = hidden.data() + b * H;
    for (size_t k = 0; k < H; ++k) {
      const float r = 1.0f / (1.0f + std::exp(-(gi[k] + gh[k])));
      const float u = 1.0f / (1.0f + std::exp(-(gi[H + k] + gh[H + k])));
      const float c = std::tanh(gi[2 * H + k] + r * gh[2 * H + k]);
      h[k] = (1.0f - u) * c + u * h[k];
    }
  }
  linear(hidden.data(), B, H, wt + layout_.wt_out, p + layout_.b_out, O, y_.data());
}

void ActorModel::forward(std::span<const float> obs, std::span<const int> agents,
                         std::span<float> hidden, std::span<float> mean,
                         std::span<float> log_std) const {
  const size_t B = agents.size(), A = static_cast<size_t>(shape_.action_dim);
  COADM_CHECK(shape_.q_actions == 0, "ActorModel::forward: a Q-value model has no Gaussian head");
  COADM_CHECK(mean.size() == B * A && log_std.size() == mean.size(), "ActorModel::forward: buffer sizes");
  trunk(obs, agents, hidden);
  for (size_t b = 0; b < B; ++b) {
    for (size_t k = 0; k < A; ++k) {
      mean[b * A + k] = y_[b * 2 * A + k];
      log_std[b * A + k] = std::clamp(y_[b * 2 * A + A + k], -5.0f, 2.0f);
    }
  }
}

void ActorModel::q_values(std::span<const float> obs, std::span<const int> agents,
                          std::span<float> hidden, std::span<float> q) const {
  COADM_CHECK(shape_.q_actions > 0, "ActorModel::q_values: not a Q-value model");
  COADM_CHECK(q.size() == agents.size() * static_cast<size_t>(shape_.q_actions),
              "ActorModel::q_values: buffer sizes");
  trunk(obs, agents, hidden);
  std::copy(y_.begin(), y_.begin() + static_cast<std::ptrdiff_t>(q.size()), q.begin());
}

void ActorModel::act(std::span<const float> obs, std::span<const int> agents,
                     std::span<float> hidden, std::span<float> action, Rng* rng,
                     double epsilon) const {
  if (shape_.q_actions > 0) {
    // Greedy row of the discrete table, or (exploring) a uniform one with probability epsilon.
    const size_t B = agents.size(), K = static_cast<size_t>(shape_.q_actions), A = sim::kActionDim;
    COADM_CHECK(action.size() == B * A && K == static_cast<size_t>(kDiscreteActions),
                "ActorModel::act: buffer sizes");
    trunk(obs, agents, hidden);
    const auto table = discrete_actions();
    for (size_t b = 0; b < B; ++b) {
      const float* q = y_.data() + b * K;
      size_t k = static_cast<size_t>(std::max_element(q, q + K) - q);
      if (rng && epsilon > 0 && rng->uniform(0.0, 1.0) < epsilon) {
        k = std::min(K - 1, static_cast<size_t>(rng->uniform(0.0, static_cast<double>(K))));
      }
      std::copy_n(table[k].begin(), A, action.begin() + static_cast<std::ptrdiff_t>(b * A));
    }
    return;
  }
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
                         {"head", shape_.q_actions > 0 ? "q" : "gaussian"},
                         {"q_actions", shape_.q_actions},
                         {"algo", algo},
                         {"expert", expert},
                         {"airframe", airframe},
                         {"version", version},
                         {"normalizer", normalizer_.to_json()},
                         {"info", info}};
  Bundle b;
  b.kind = "actor";
  auto floats = [](const std::vector<float>& v) {
    std::string w(v.size() * sizeof(float), '\0');
    std::memcpy(w.data(), v.data(), w.size());
    return w;
  };
  if (predictor) {
    meta["predictor"] = {{"shape", predict::to_json(predictor->model.shape())},
                         {"scale", predict::to_json(predictor->scale)},
                         {"embedding", predictor->embedding}};
    b.sections["predictor"] = floats(predictor->model.parameters());
  }
  b.sections["meta"] = meta.dump();
  b.sections["weights"] = floats(params_);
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
    const std::string head = meta.value("head", std::string("gaussian"));
    if (head == "q") {
      s.q_actions = meta.at("q_actions").get<int>();
    } else if (head != "gaussian") {
      throw UserError(origin + ": actor head '" + head + "', expected gaussian or q");
    }
    if (s.obs_dim <= 0 || s.n_agents <= 0 || s.hidden <= 0 || s.action_dim != sim::kActionDim ||
        (head == "q" && s.q_actions != kDiscreteActions)) {
      throw UserError(origin + ": actor meta has an impossible shape");
    }
    ActorModel m(s);
    m.algo = meta.value("algo", std::string("coadm"));
    m.expert = meta.value("expert", std::string());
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
    m.pack();
    if (meta.contains("predictor")) {
      const nlohmann::json& pj = meta.at("predictor");
      ActorPredictor p;
      p.model = predict::PredictorModel(predict::predictor_shape_from_json(pj.at("shape"), origin));
      p.scale = predict::graph_scale_from_json(pj.at("scale"), origin);
      p.embedding = pj.at("embedding").get<bool>();
      const std::string& pw = b.at("predictor", origin);
      if (pw.size() != p.model.shape().parameter_count() * sizeof(float)) {
        throw UserError(origin + ": predictor weights have " + std::to_string(pw.size() / sizeof(float)) +
                        " floats, its shape needs " + std::to_string(p.model.shape().parameter_count()));
      }
      std::vector<float> flat(pw.size() / sizeof(float));
      std::memcpy(flat.data(), pw.data(), pw.size());
      p.model.set_parameters(flat);
      if (p.embedding_dim() >= s.obs_dim || p.model.shape().graph.uavs < s.n_agents) {
        throw UserError(origin + ": the predictor's embedding or node count does not fit the actor");
      }
      m.predictor = std::move(p);
    }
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
  if (spec.obs_dim != model_.world_obs_dim()) {
    throw UserError(model_.algo + " policy: the actor was trained on observations of " +
                    std::to_string(model_.world_obs_dim()) + " floats, this world gives " +
                    std::to_string(spec.obs_dim) + " (other sensor or neighbour settings)");
  }
  if (spec.n_uav > s.n_agents) {
    throw UserError(model_.algo + " policy: the actor knows " + std::to_string(s.n_agents) +
                    " agent ids, this world flies " + std::to_string(spec.n_uav) + " UAVs");
  }
  if (model_.airframe != sim::to_string(spec.airframe)) {
    throw UserError(model_.algo + " policy: the actor was trained for the " + model_.airframe +
                    ", this world flies the " + sim::to_string(spec.airframe));
  }
}

void ActorPolicy::reset(int uav, std::span<float> recurrent) {
  sim::Policy::reset(uav, recurrent);
  if (uav >= 0 && static_cast<size_t>(uav) < histories_.size()) histories_[static_cast<size_t>(uav)].reset();
}

void ActorPolicy::act(const sim::Observation& obs, std::span<float> recurrent,
                      std::span<float> action) {
  const int id = obs.view.uav;
  std::span<const float> input = obs.features;
  if (model_.predictor && model_.predictor->embedding) {
    // This decision's graph frame joins the UAV's window; the self node's
    // embedding completes the actor's input.
    const ActorPredictor& p = *model_.predictor;
    if (histories_.empty()) {
      histories_.assign(static_cast<size_t>(model_.shape().n_agents),
                        predict::GraphHistory(p.model.shape().graph, p.scale));
      batch_.emplace(p.model.shape());
    }
    COADM_CHECK(id >= 0 && static_cast<size_t>(id) < histories_.size(), "coadm policy: UAV id");
    predict::GraphHistory& h = histories_[static_cast<size_t>(id)];
    h.push(obs.view);
    batch_->clear();
    batch_->add(h);
    batch_->run(p.model);
    const auto emb = batch_->embedding(0, id);
    input_.assign(obs.features.begin(), obs.features.end());
    input_.insert(input_.end(), emb.begin(), emb.end());
    input = input_;
  }
  model_.act(input, std::span<const int>(&id, 1), recurrent, action, stochastic_ ? &rng_ : nullptr);
}

std::string ActorModel::method() const {
  if (expert.empty() || expert == "none") return algo;
  return algo + "-bc";
}

std::unique_ptr<sim::Policy> load_actor_policy(const std::string& path, sim::AirframeType airframe,
                                               const std::string& method) {
  ActorModel m = ActorModel::load(path);
  const bool bc_method = method.size() > 3 && method.ends_with("-bc");
  const std::string algo = bc_method ? method.substr(0, method.size() - 3) : method;
  if (m.algo != algo) {
    throw UserError(path + ": actor trained by " + m.algo + ", requested as --method " + method +
                    " (use --method " + m.method() + ")");
  }
  if (m.algo == "coadm" && m.expert.empty()) {
    throw UserError(path + ": the actor file does not record whether a planner took part in its "
                    "training (written before the field existed), so it is neither --method coadm "
                    "(no planner) nor coadm-bc (distilled from a planner); retrain it");
  }
  if (bc_method && m.expert == "none") {
    throw UserError(path + ": actor trained with no planner, requested as --method " + method +
                    " (distilled from a planner); use --method " + m.method());
  }
  if (!bc_method && !m.expert.empty() && m.expert != "none") {
    throw UserError(path + ": actor learned from the " + m.expert + " planner's actions "
                    "(demonstrations, labels, behaviour cloning), requested as --method " + method +
                    ", which means no planner in training; use --method " + m.method());
  }
  if (m.airframe != sim::to_string(airframe)) {
    throw UserError(path + ": actor trained for the " + m.airframe + ", requested for the " +
                    sim::to_string(airframe));
  }
  return std::make_unique<ActorPolicy>(std::move(m));
}

}  // namespace coadm::rl
