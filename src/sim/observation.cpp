#include "sim/observation.hpp"

#include <cmath>
#include <fmt/format.h>

namespace coadm::sim {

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
  l.size = l.ray_offset + l.rays;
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
                          "rel_vel.y", "rel_vel.z"}) {
      n.push_back(fmt::format("nbr{}.{}", k, f));
    }
  }
  for (int r = 0; r < rays; ++r) n.push_back(fmt::format("ray{}", r));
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

}  // namespace coadm::sim
