#include "sim/sensing.hpp"

#include <algorithm>

#include "sim/world.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

Sensing::Sensing(const WorldConfig& cfg, const ObsLayout& layout, int n_uav)
    : cfg_(&cfg), layout_(&layout), n_(n_uav) {
  const auto un = static_cast<size_t>(n_uav);
  views_.resize(un);
  nbrs_.assign(un, std::vector<NeighbourInfo>(static_cast<size_t>(std::max(1, layout.neighbours))));
  ranges_.assign(un, std::vector<float>(static_cast<size_t>(layout.rays)));
  ray_world_.assign(un, std::vector<Vector3d>(static_cast<size_t>(layout.rays)));
  sensed_.assign(un, {});
  for (auto& ids : sensed_) ids.reserve(256);
  nearest_.resize(un);
  near_obs_.assign(un, std::vector<LocalView::ObstaclePoint>(static_cast<size_t>(std::max(1, layout.obstacles))));
  scratch_obs_.reserve(256);
  scratch_nbr_.reserve(un);
}

void Sensing::sense(int i, bool advance_waypoint, WorldState& s, const Scenario& scenario,
                    std::span<const Vector3d> offsets, const CommNetwork& comm, Rng& noise,
                    std::span<float> features) {
  const auto ui = static_cast<size_t>(i);
  const WorldConfig& cfg = *cfg_;
  const ObsLayout& layout = *layout_;
  const SensorConfig& sc = cfg.sensor;
  const NoiseConfig& nc = sc.noise;
  const double nsig = s.noise_scale;
  const geom::ObstacleField& field = scenario.field;
  LocalView& v = views_[ui];

  // Own state as sensed.
  v.uav = i;
  v.time_s = s.time_s;
  v.airframe = &cfg.airframe;
  v.pos = s.pos[ui];
  v.vel = s.vel[ui];
  v.rpy = s.rpy[ui];
  v.omega = s.omega[ui];
  v.airspeed = cfg.airframe.type == AirframeType::kMultirotor ? s.vel[ui].norm() : s.fw[ui].airspeed;
  if (nsig > 0) {
    for (int a = 0; a < 3; ++a) {
      v.pos(a) += noise.normal(0.0, nc.pos_sigma_m * nsig);
      v.vel(a) += noise.normal(0.0, nc.vel_sigma_mps * nsig);
      v.rpy(a) += noise.normal(0.0, nc.att_sigma_rad * nsig);
      v.omega(a) += noise.normal(0.0, nc.rate_sigma_rps * nsig);
    }
  }
  v.offset = offsets[ui];
  v.formation_offsets = offsets;
  v.formation_heading = scenario.heading;
  v.field = &field;
  v.sensing_range = sc.range_m;

  // Obstacles within sensing range (true geometry) and the nearest one.
  std::vector<int>& ids = sensed_[ui];
  field.gather(s.pos[ui], sc.range_m, ids);
  nearest_[ui] = field.nearest(s.pos[ui], ids);
  if (nearest_[ui].distance > sc.range_m) nearest_[ui] = geom::Nearest{};
  v.sensed_obstacles = ids;
  // The nearest sensed obstacles: closest surface point and clearance.
  {
    auto& cand = scratch_obs_;
    cand.clear();
    const double body = cfg.airframe.body_radius();
    for (int id : ids) {
      Vector3d c;
      const double d = field.distance(id, s.pos[ui], &c);
      if (d > sc.range_m) continue;
      cand.push_back({c, d - body, id});
    }
    const size_t k = std::min(cand.size(), static_cast<size_t>(layout.obstacles));
    std::partial_sort(cand.begin(), cand.begin() + static_cast<std::ptrdiff_t>(k), cand.end(),
                      [](const auto& a, const auto& b) { return a.clearance < b.clearance; });
    auto& out = near_obs_[ui];
    for (size_t q = 0; q < k; ++q) {
      out[q] = cand[q];
      if (nsig > 0) {
        for (int a = 0; a < 3; ++a) out[q].closest(a) += noise.normal(0.0, nc.range_sigma_m * nsig);
      }
    }
    v.nearest_obstacles = std::span<const LocalView::ObstaclePoint>(out.data(), k);
  }

  // Range finder in the heading frame; the ground plane z = 0 is sensed too.
  const double yaw = s.rpy[ui].z();
  std::vector<float>& rng_out = ranges_[ui];
  std::vector<Vector3d>& dirs = ray_world_[ui];
  for (int r = 0; r < layout.rays; ++r) {
    const Vector3d d = rotate_yaw(layout.ray_dirs[static_cast<size_t>(r)], yaw);
    dirs[static_cast<size_t>(r)] = d;
    double t = sc.range_m;
    if (!ids.empty()) t = std::min(t, field.raycast(s.pos[ui], d, sc.range_m, ids).t);
    if (d.z() < -1e-9) t = std::min(t, std::max(0.0, s.pos[ui].z()) / -d.z());
    if (nsig > 0 && t < sc.range_m) t += noise.normal(0.0, nc.range_sigma_m * nsig);
    rng_out[static_cast<size_t>(r)] = static_cast<float>(std::clamp(t, 0.0, sc.range_m));
  }
  v.ranges = rng_out;
  v.ray_dirs = dirs;

  // Neighbours from held packets: within comm range and fresh, nearest first.
  auto& cand = scratch_nbr_;
  cand.clear();
  const auto un = static_cast<size_t>(n_);
  for (int j = 0; j < n_; ++j) {
    if (j == i) continue;
    const CommNetwork::Packet& p = comm.held(i, j);
    if (!p.received() || s.time_s - p.time_s > cfg.comm.max_age_s + 1e-9) continue;
    if (s.status[static_cast<size_t>(j)] == UavStatus::kCrashed) continue;
    const double d = (p.pos - v.pos).norm();
    if (d < cfg.comm.range_m) cand.emplace_back(d, j);
  }

  // Formation centre estimate (one-hop consensus, sim/observation.hpp): the
  // mean of p_j - d_j over itself (sensed) and every fresh neighbour it hears
  // (held packets, so latency and loss apply), summed in id order (cand is
  // still in id order here).
  Vector3d c = Vector3d::Zero();
  for (size_t q = 0, j = 0; j < un; ++j) {
    if (j == ui) {
      c += v.pos - offsets[ui];
    } else if (q < cand.size() && static_cast<size_t>(cand[q].second) == j) {
      c += comm.held(i, static_cast<int>(j)).pos - offsets[j];
      ++q;
    }
  }
  c /= static_cast<double>(cand.size() + 1);
  s.centre_estimate[ui] = c;
  // Own target: it moves on when its own centre estimate is close enough.
  const int last = static_cast<int>(scenario.waypoints.size()) - 1;
  int& wp = s.waypoint[ui];
  if (advance_waypoint && wp < last &&
      (c - scenario.waypoints[static_cast<size_t>(wp)]).norm() < cfg.episode.waypoint_radius_m) {
    ++wp;
  }
  v.goal = scenario.waypoints[static_cast<size_t>(wp)] + offsets[ui];
  v.slot = c + offsets[ui];
  v.final_target = wp == last;

  std::sort(cand.begin(), cand.end());
  const size_t k = std::min(cand.size(), static_cast<size_t>(layout.neighbours));
  std::vector<NeighbourInfo>& nb = nbrs_[ui];
  for (size_t q = 0; q < k; ++q) {
    const int j = cand[q].second;
    const CommNetwork::Packet& p = comm.held(i, j);
    nb[q] = NeighbourInfo{j, p.pos - v.pos, p.vel - v.vel, s.time_s - p.time_s};
  }
  v.neighbours = std::span<const NeighbourInfo>(nb.data(), k);

  encode_local_observation(v, cfg, layout, features);
}

}  // namespace coadm::sim
