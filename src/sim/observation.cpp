#include "sim/observation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.hpp"

namespace coadm::sim {

using Eigen::Vector3d;

namespace {
float clip(double x, double lo, double hi) {
  return static_cast<float>(std::clamp(x, lo, hi));
}
}  // namespace

ObsLayout ObsLayout::make(const SensorConfig& s, int n_uav) {
  ObsLayout l;
  l.neighbours = s.max_neighbours;
  l.neighbour_offset = kOwnSize;
  l.ray_offset = kOwnSize + kNeighbourStride * l.neighbours;
  for (int k = 0; k < s.ring_rays; ++k) {
    const double a = 2.0 * M_PI * k / s.ring_rays;
    l.ray_dirs.emplace_back(std::cos(a), std::sin(a), 0.0);
  }
  const double tilt = s.tilt_deg * M_PI / 180.0;
  for (int ring = 0; ring < s.tilted_rings; ++ring) {
    const double el = ring == 0 ? -tilt : tilt;
    for (int k = 0; k < s.tilted_ring_rays; ++k) {
      const double a = 2.0 * M_PI * (k + 0.5) / s.tilted_ring_rays;
      l.ray_dirs.emplace_back(std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), std::sin(el));
    }
  }
  l.rays = static_cast<int>(l.ray_dirs.size());
  l.obstacles = s.obstacle_features;
  l.obstacle_offset = l.ray_offset + l.rays;
  l.size = l.obstacle_offset + kObstacleStride * l.obstacles;
  l.global_size = kGlobalPerUav * n_uav + 1;
  return l;
}

std::vector<std::string> ObsLayout::feature_names() const {
  std::vector<std::string> n = {"goal_dir.x", "goal_dir.y", "goal_dir.z", "goal_dist",
                                "slot.x",     "slot.y",     "slot.z",     "vel.x",
                                "vel.y",      "vel.z",      "roll",       "pitch",
                                "yaw_sin",    "yaw_cos",    "rate.x",     "rate.y",
                                "rate.z",     "alt",        "time"};
  for (int k = 0; k < neighbours; ++k) {
    for (const char* f : {"present", "rel_pos.x", "rel_pos.y", "rel_pos.z", "rel_vel.x",
                          "rel_vel.y", "rel_vel.z", "slot_err.x", "slot_err.y", "slot_err.z"}) {
      n.push_back(fmt::format("nbr{}.{}", k, f));
    }
  }
  for (int r = 0; r < rays; ++r) n.push_back(fmt::format("ray{}", r));
  for (int k = 0; k < obstacles; ++k) {
    for (const char* f : {"present", "closest.x", "closest.y", "closest.z", "clearance"}) {
      n.push_back(fmt::format("obst{}.{}", k, f));
    }
  }
  return n;
}

std::string ObsLayout::describe() const {
  std::string s = fmt::format("local observation: {} floats (heading frame)\n", size);
  const auto names = feature_names();
  for (size_t i = 0; i < names.size(); ++i) {
    const bool ray = static_cast<int>(i) >= ray_offset;
    if (ray) {
      const auto& d = ray_dirs[i - static_cast<size_t>(ray_offset)];
      s += fmt::format("  {:3d}  {:<16} dir [{:+.3f} {:+.3f} {:+.3f}]\n", i, names[i], d.x(),
                       d.y(), d.z());
    } else {
      s += fmt::format("  {:3d}  {}\n", i, names[i]);
    }
  }
  s += fmt::format("global state: {} floats ({} per UAV + elapsed time)\n", global_size,
                   kGlobalPerUav);
  return s;
}

void encode_local_observation(const LocalView& v, const WorldConfig& cfg, const ObsLayout& layout,
                              std::span<float> out) {
  COADM_ASSERT(out.size() == static_cast<size_t>(layout.size));
  using L = ObsLayout;
  float* o = out.data();
  const double vmax = cfg.airframe.max_speed();
  const double len = std::max(1.0, cfg.scenario.length_m);
  const double wmax = cfg.airframe.max_angular_rate();
  const double yaw = v.rpy.z();
  // Own state in the heading frame.
  const Vector3d to_goal = rotate_yaw(v.goal - v.pos, -yaw);
  const double gd = to_goal.norm();
  const Vector3d gdir = gd > 1e-9 ? Vector3d(to_goal / gd) : Vector3d::Zero();
  const Vector3d to_slot = rotate_yaw(v.slot - v.pos, -yaw) / cfg.formation.spacing_m;
  const Vector3d vel_h = rotate_yaw(v.vel, -yaw) / vmax;
  for (int a = 0; a < 3; ++a) {
    o[L::kGoalDir + a] = static_cast<float>(gdir(a));
    o[L::kSlotOffset + a] = clip(to_slot(a), -5, 5);
    o[L::kVelocity + a] = clip(vel_h(a), -3, 3);
    o[L::kBodyRates + a] = clip(v.omega(a) / wmax, -5, 5);
  }
  o[L::kGoalDist] = clip(gd / len, 0, 2);
  o[L::kRoll] = static_cast<float>(v.rpy.x());
  o[L::kPitch] = static_cast<float>(v.rpy.y());
  const double dyaw = yaw - v.formation_heading;
  o[L::kYawSin] = static_cast<float>(std::sin(dyaw));
  o[L::kYawCos] = static_cast<float>(std::cos(dyaw));
  o[L::kAltitude] = clip((v.pos.z() - v.goal.z()) / cfg.scenario.altitude_m, -2, 2);
  o[L::kTime] = static_cast<float>(v.time_s / cfg.episode.time_limit_s);
  // Neighbours, nearest first; absent entries are zeros.
  const size_t k = v.neighbours.size();
  for (int q = 0; q < layout.neighbours; ++q) {
    float* e = o + layout.neighbour_offset + q * L::kNeighbourStride;
    if (static_cast<size_t>(q) < k) {
      const NeighbourInfo& nb = v.neighbours[static_cast<size_t>(q)];
      const Vector3d rp = rotate_yaw(nb.rel_pos, -yaw) / cfg.comm.range_m;
      const Vector3d rv = rotate_yaw(nb.rel_vel, -yaw) / vmax;
      // Formation error against this neighbour: (p_j - p_i) - (d_j - d_i). The
      // packet names its sender, and every UAV knows the mission's offsets.
      Vector3d err = Vector3d::Zero();
      if (nb.id >= 0 && static_cast<size_t>(nb.id) < v.formation_offsets.size()) {
        err = rotate_yaw(nb.rel_pos - (v.formation_offsets[static_cast<size_t>(nb.id)] - v.offset), -yaw) /
              cfg.formation.spacing_m;
      }
      e[L::kNbrPresent] = 1.0f;
      for (int a = 0; a < 3; ++a) {
        e[L::kNbrRelPos + a] = static_cast<float>(rp(a));
        e[L::kNbrRelVel + a] = clip(rv(a), -3, 3);
        e[L::kNbrSlotError + a] = clip(err(a), -5, 5);
      }
    } else {
      std::fill(e, e + L::kNeighbourStride, 0.0f);
    }
  }
  // Range finder, as a fraction of the sensing range.
  float* ro = o + layout.ray_offset;
  for (int r = 0; r < layout.rays; ++r) {
    ro[r] = static_cast<float>(v.ranges[static_cast<size_t>(r)] / cfg.sensor.range_m);
  }
  // Nearest sensed obstacles.
  const size_t m = v.nearest_obstacles.size();
  for (int q = 0; q < layout.obstacles; ++q) {
    float* e = o + layout.obstacle_offset + q * L::kObstacleStride;
    if (static_cast<size_t>(q) < m) {
      const LocalView::ObstaclePoint& op = v.nearest_obstacles[static_cast<size_t>(q)];
      const Vector3d rel = rotate_yaw(op.closest - v.pos, -yaw) / cfg.sensor.range_m;
      e[L::kObsPresent] = 1.0f;
      for (int a = 0; a < 3; ++a) e[L::kObsClosest + a] = clip(rel(a), -2, 2);
      e[L::kObsClearance] = clip(op.clearance / cfg.sensor.range_m, -1, 2);
    } else {
      std::fill(e, e + L::kObstacleStride, 0.0f);
    }
  }
}

void encode_global_state(std::span<const GlobalUavState> uavs, double time_s,
                         const WorldConfig& cfg, const ObsLayout& layout, std::span<float> out) {
  COADM_ASSERT(out.size() == static_cast<size_t>(layout.global_size));
  COADM_ASSERT(uavs.size() * ObsLayout::kGlobalPerUav + 1 == out.size());
  using L = ObsLayout;
  const double vmax = cfg.airframe.max_speed();
  const double len = std::max(1.0, cfg.scenario.length_m);
  const double wmax = cfg.airframe.max_angular_rate();
  float* g = out.data();
  for (size_t i = 0; i < uavs.size(); ++i) {
    const GlobalUavState& u = uavs[i];
    float* e = g + i * L::kGlobalPerUav;
    const Vector3d to_goal = (u.final_goal - u.pos) / len;
    const Vector3d ferr = (u.pos - u.slot) / cfg.formation.spacing_m;
    const Vector3d obst = u.obstacle_sensed
                              ? Vector3d((u.obstacle_point - u.pos) / cfg.sensor.range_m)
                              : Vector3d::Zero();
    for (int a = 0; a < 3; ++a) {
      e[L::kGGoalOffset + a] = clip(to_goal(a), -2, 2);
      e[L::kGFormationError + a] = clip(ferr(a), -5, 5);
      e[L::kGVelocity + a] = clip(u.vel(a) / vmax, -3, 3);
      e[L::kGAttitude + a] = static_cast<float>(u.rpy(a));
      e[L::kGBodyRates + a] = clip(u.omega(a) / wmax, -5, 5);
      e[L::kGObstacle + a] = static_cast<float>(obst(a));
    }
    e[L::kGStatus + 0] = u.flying;
    e[L::kGStatus + 1] = u.done;
    e[L::kGStatus + 2] = u.crashed;
  }
  g[layout.global_size - 1] = static_cast<float>(time_s / cfg.episode.time_limit_s);
}

}  // namespace coadm::sim
