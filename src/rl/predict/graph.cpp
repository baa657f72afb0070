#include "rl/predict/graph.hpp"

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace coadm::rl::predict {

namespace {
using Eigen::Vector3d;
using F = NodeFeature;

// World -> formation frame: rotation about z by -heading.
Vector3d to_formation(const Vector3d& v, double heading) {
  const double c = std::cos(heading), s = std::sin(heading);
  return {c * v.x() + s * v.y(), -s * v.x() + c * v.y(), v.z()};
}

float clip3(double v) { return static_cast<float>(std::clamp(v, -3.0, 3.0)); }

void put3(float* dst, const Vector3d& v, double scale) {
  for (int a = 0; a < 3; ++a) dst[a] = clip3(v(a) / scale);
}

void clear_frame(GraphFrame& f, const GraphShape& shape) {
  const size_t n = static_cast<size_t>(shape.nodes());
  f.x.assign(shape.frame_floats(), 0.0f);
  f.mask.assign(n, 0.0f);
  f.adj.assign(n * n, 0.0f);
  f.ids.assign(n, -1);
  f.pos.assign(n, Vector3d::Zero());
  f.vel.assign(n, Vector3d::Zero());
  f.time_s = 0.0;
}
}  // namespace

GraphScale graph_scale(const sim::WorldConfig& cfg) {
  GraphScale s;
  s.position_m = cfg.comm.range_m;
  s.edge_range_m = cfg.comm.range_m;
  s.speed_mps = cfg.airframe.max_speed();
  s.accel_mps2 = cfg.airframe.max_speed();  // max speed gained in one second
  s.rate_rps = cfg.airframe.max_angular_rate();
  s.decision_dt_s = cfg.episode.decision_dt_s;
  return s;
}

nlohmann::json to_json(const GraphScale& s) {
  return {{"position_m", s.position_m}, {"speed_mps", s.speed_mps}, {"accel_mps2", s.accel_mps2},
          {"rate_rps", s.rate_rps},     {"edge_range_m", s.edge_range_m},
          {"decision_dt_s", s.decision_dt_s}};
}

GraphScale graph_scale_from_json(const nlohmann::json& j, const std::string& origin) {
  GraphScale s;
  const std::pair<const char*, double*> fields[] = {
      {"position_m", &s.position_m}, {"speed_mps", &s.speed_mps},
      {"accel_mps2", &s.accel_mps2}, {"rate_rps", &s.rate_rps},
      {"edge_range_m", &s.edge_range_m}, {"decision_dt_s", &s.decision_dt_s}};
  for (const auto& [key, value] : fields) {
    if (!j.contains(key) || !j[key].is_number() || !(j[key].get<double>() > 0)) {
      throw UserError(origin + ": predictor scale needs a positive '" + key + "' (has " +
                      (j.contains(key) ? j[key].dump() : "nothing") + ")");
    }
    *value = j[key].get<double>();
  }
  return s;
}

Vector3d formation_to_world(const Vector3d& v, double heading) {
  return to_formation(v, -heading);
}

double association_weight(double distance_m, double edge_range_m) {
  if (!(distance_m < edge_range_m)) return 0.0;
  const double sigma = 0.5 * edge_range_m;
  return std::exp(-distance_m * distance_m / (2.0 * sigma * sigma));
}

void normalize_adjacency(std::span<const float> weights, std::span<const float> mask, int nodes,
                         std::span<float> adj_hat) {
  const size_t n = static_cast<size_t>(nodes);
  COADM_CHECK(weights.size() == n * n && mask.size() == n && adj_hat.size() == n * n,
              "adjacency sizes");
  // D_ii = 1 + sum_j A_ij over present j (the self loop of A + I); D_ii^-1/2
  // waits on the diagonal (no scratch) until the off-diagonal entries are done.
  auto inv_sqrt_deg = [&](size_t i) { return static_cast<double>(adj_hat[i * n + i]); };
  for (size_t i = 0; i < n; ++i) {
    double d = 1.0;
    for (size_t j = 0; j < n; ++j) {
      if (j != i && mask[j] > 0.0f) d += weights[i * n + j];
    }
    adj_hat[i * n + i] = mask[i] > 0.0f ? static_cast<float>(1.0 / std::sqrt(d)) : 0.0f;
  }
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double a = (mask[i] > 0.0f && mask[j] > 0.0f) ? weights[i * n + j] : 0.0;
      adj_hat[i * n + j] = static_cast<float>(inv_sqrt_deg(i) * a * inv_sqrt_deg(j));
    }
  }
  for (size_t i = 0; i < n; ++i) adj_hat[i * n + i] *= adj_hat[i * n + i];  // D^-1/2 I D^-1/2
}

void write_window(std::span<const GraphFrame* const> frames, const GraphShape& shape,
                  std::span<float> x, std::span<float> adj, std::span<float> mask) {
  const size_t T = static_cast<size_t>(shape.window), n = static_cast<size_t>(shape.nodes());
  const size_t fx = shape.frame_floats(), fa = n * n;
  COADM_CHECK(frames.size() <= T && x.size() == T * fx && adj.size() == T * fa &&
                  mask.size() == T * n,
              "window sizes");
  const size_t pad = T - frames.size();
  std::fill(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(pad * fx), 0.0f);
  std::fill(adj.begin(), adj.begin() + static_cast<std::ptrdiff_t>(pad * fa), 0.0f);
  std::fill(mask.begin(), mask.begin() + static_cast<std::ptrdiff_t>(pad * n), 0.0f);
  for (size_t k = 0; k < frames.size(); ++k) {
    const GraphFrame& f = *frames[k];
    std::copy(f.x.begin(), f.x.end(), x.begin() + static_cast<std::ptrdiff_t>((pad + k) * fx));
    std::copy(f.adj.begin(), f.adj.end(), adj.begin() + static_cast<std::ptrdiff_t>((pad + k) * fa));
    std::copy(f.mask.begin(), f.mask.end(), mask.begin() + static_cast<std::ptrdiff_t>((pad + k) * n));
  }
}

GraphBuilder::GraphBuilder(const GraphShape& shape, const GraphScale& scale)
    : shape_(shape), scale_(scale) {
  COADM_CHECK(shape.uavs > 0 && shape.obstacles >= 0 && shape.window > 0, "graph shape");
  reset();
}

void GraphBuilder::reset() {
  prev_vel_.assign(static_cast<size_t>(shape_.uavs), Vector3d::Zero());
  prev_ok_.assign(static_cast<size_t>(shape_.uavs), 0);
  seen_.assign(static_cast<size_t>(shape_.uavs), 0);
}

void GraphBuilder::build(const sim::LocalView& view, GraphFrame& out) {
  clear_frame(out, shape_);
  out.time_s = view.time_s;
  const double h = view.formation_heading;
  const double dt = scale_.decision_dt_s;
  const Vector3d self_pos = to_formation(view.pos, h);
  std::vector<uint8_t>& seen = seen_;
  std::fill(seen.begin(), seen.end(), 0);

  // One UAV node: position, velocity, acceleration from its previous
  // velocity, and angular velocity (own body rates, or a neighbour's turn rate).
  auto put_uav = [&](int id, const Vector3d& pos_f, const Vector3d& vel_f, const Vector3d* rates,
                     bool self) {
    if (id < 0 || id >= shape_.uavs) return;
    const size_t q = static_cast<size_t>(id);
    float* x = out.x.data() + q * F::kSize;
    put3(x + F::kPos, pos_f - self_pos, scale_.position_m);
    put3(x + F::kVel, vel_f, scale_.speed_mps);
    Vector3d acc = Vector3d::Zero();
    if (prev_ok_[q]) acc = (vel_f - prev_vel_[q]) / dt;
    put3(x + F::kAcc, acc, scale_.accel_mps2);
    Vector3d w = Vector3d::Zero();
    if (rates) {
      w = *rates;
    } else if (vel_f.squaredNorm() > 1e-6) {
      w = vel_f.cross(acc) / vel_f.squaredNorm();
    }
    put3(x + F::kRate, w, scale_.rate_rps);
    x[F::kType + (self ? 0 : 1)] = 1.0f;
    out.mask[q] = 1.0f;
    out.ids[q] = id;
    out.pos[q] = pos_f;
    out.vel[q] = vel_f;
    prev_vel_[q] = vel_f;
    seen[q] = 1;
  };
  const Vector3d own_rates = view.omega;  // body frame; the rates keep their meaning
  put_uav(view.uav, self_pos, to_formation(view.vel, h), &own_rates, true);
  for (const sim::NeighbourInfo& nb : view.neighbours) {
    put_uav(nb.id, self_pos + to_formation(nb.rel_pos, h), to_formation(view.vel + nb.rel_vel, h),
            nullptr, false);
  }
  // A UAV not heard this frame starts its acceleration anew when heard again.
  for (size_t q = 0; q < seen.size(); ++q) prev_ok_[q] = seen[q];

  // Obstacle nodes: the nearest sensed obstacles' closest surface points (static).
  const size_t m = std::min(view.nearest_obstacles.size(), static_cast<size_t>(shape_.obstacles));
  for (size_t k = 0; k < m; ++k) {
    const auto& ob = view.nearest_obstacles[k];
    const size_t q = static_cast<size_t>(shape_.uavs) + k;
    float* x = out.x.data() + q * F::kSize;
    const Vector3d p = to_formation(ob.closest, h);
    put3(x + F::kPos, p - self_pos, scale_.position_m);
    x[F::kType + 2] = 1.0f;
    out.mask[q] = 1.0f;
    out.ids[q] = ob.id;
    out.pos[q] = p;
  }

  // Eq. 4: association weights under the edge range, then A_hat.
  const size_t n = static_cast<size_t>(shape_.nodes());
  weights_.assign(n * n, 0.0f);
  for (size_t i = 0; i < n; ++i) {
    if (out.mask[i] <= 0.0f) continue;
    for (size_t j = i + 1; j < n; ++j) {
      if (out.mask[j] <= 0.0f) continue;
      const float w =
          static_cast<float>(association_weight((out.pos[i] - out.pos[j]).norm(), scale_.edge_range_m));
      weights_[i * n + j] = weights_[j * n + i] = w;
    }
  }
  normalize_adjacency(weights_, out.mask, shape_.nodes(), out.adj);
}

GraphHistory::GraphHistory(const GraphShape& shape, const GraphScale& scale)
    : builder_(shape, scale) {}

void GraphHistory::reset() {
  builder_.reset();
  frames_.clear();
}

void GraphHistory::push(const sim::LocalView& view) {
  builder_.build(view, spare_);
  if (static_cast<int>(frames_.size()) == shape().window) {
    GraphFrame old = std::move(frames_.front());
    frames_.pop_front();
    frames_.push_back(std::move(spare_));
    spare_ = std::move(old);
  } else {
    frames_.push_back(std::move(spare_));
    spare_ = GraphFrame{};
  }
}

void GraphHistory::window(std::span<float> x, std::span<float> adj, std::span<float> mask) const {
  ptrs_.clear();
  for (const GraphFrame& f : frames_) ptrs_.push_back(&f);
  write_window(ptrs_, shape(), x, adj, mask);
}

void prediction_target(const GraphFrame& now, const GraphFrame& later, const GraphShape& shape,
                       const GraphScale& scale, std::span<float> target, std::span<float> mask) {
  const size_t n = static_cast<size_t>(shape.nodes());
  COADM_CHECK(target.size() == n * kTargetSize && mask.size() == n, "target sizes");
  std::fill(target.begin(), target.end(), 0.0f);
  std::fill(mask.begin(), mask.end(), 0.0f);
  for (size_t q = 0; q < n; ++q) {
    if (now.mask[q] <= 0.0f) continue;
    // The same node later: UAVs keep their slot, obstacles are found by index.
    int r = -1;
    if (q < static_cast<size_t>(shape.uavs)) {
      if (later.mask[q] > 0.0f) r = static_cast<int>(q);
    } else {
      for (size_t k = static_cast<size_t>(shape.uavs); k < n; ++k) {
        if (later.mask[k] > 0.0f && later.ids[k] == now.ids[q]) r = static_cast<int>(k);
      }
    }
    if (r < 0) continue;
    float* t = target.data() + q * kTargetSize;
    const size_t rr = static_cast<size_t>(r);
    for (int a = 0; a < 3; ++a) {
      t[a] = static_cast<float>((later.pos[rr](a) - now.pos[q](a)) / scale.position_m);
      t[3 + a] = static_cast<float>((later.vel[rr](a) - now.vel[q](a)) / scale.speed_mps);
    }
    mask[q] = 1.0f;
  }
}

void constant_velocity_prediction(const GraphFrame& now, const GraphShape& shape,
                                  const GraphScale& scale, int horizon, std::span<float> out) {
  const size_t n = static_cast<size_t>(shape.nodes());
  COADM_CHECK(out.size() == n * kTargetSize, "prediction size");
  std::fill(out.begin(), out.end(), 0.0f);
  const double dt = horizon * scale.decision_dt_s;
  for (size_t q = 0; q < n; ++q) {
    if (now.mask[q] <= 0.0f) continue;
    for (int a = 0; a < 3; ++a) {
      out[q * kTargetSize + a] = static_cast<float>(now.vel[q](a) * dt / scale.position_m);
    }
  }
}

void PredictionSamples::add_episode(std::span<const GraphFrame> episode, const GraphScale& scale,
                                    int first) {
  COADM_CHECK(horizon > 0 && first >= 0, "horizon, first window");
  const int len = static_cast<int>(episode.size());
  std::vector<const GraphFrame*> ptrs;
  for (int t = first; t + horizon < len; ++t) {
    ptrs.clear();
    for (int k = std::max(0, t - shape.window + 1); k <= t; ++k) {
      ptrs.push_back(&episode[static_cast<size_t>(k)]);
    }
    // The slot: appended, or the oldest one of a full ring.
    size_t s = count;
    if (capacity > 0 && count == capacity) {
      s = next;
    } else {
      ++count;
      x.resize(count * x_size());
      adj.resize(count * adj_size());
      mask.resize(count * mask_size());
      target.resize(count * target_size());
      target_mask.resize(count * static_cast<size_t>(shape.nodes()));
      constant_velocity.resize(count * target_size());
    }
    if (capacity > 0) next = (s + 1) % capacity;
    write_window(ptrs, shape, std::span<float>(x).subspan(s * x_size(), x_size()),
                 std::span<float>(adj).subspan(s * adj_size(), adj_size()),
                 std::span<float>(mask).subspan(s * mask_size(), mask_size()));
    const GraphFrame& now = episode[static_cast<size_t>(t)];
    const GraphFrame& later = episode[static_cast<size_t>(t + horizon)];
    const size_t nn = static_cast<size_t>(shape.nodes());
    prediction_target(now, later, shape, scale,
                      std::span<float>(target).subspan(s * target_size(), target_size()),
                      std::span<float>(target_mask).subspan(s * nn, nn));
    constant_velocity_prediction(now, shape, scale, horizon,
                                 std::span<float>(constant_velocity).subspan(s * target_size(), target_size()));
  }
}

}  // namespace coadm::rl::predict
