// Episode trajectories: recording and the file format the metrics and the
// viewer read.
//
// File format (.ctraj), version 1, little-endian:
//   bytes 0..7    magic "COADMTRJ"
//   bytes 8..11   uint32 format version (1)
//   bytes 12..19  uint64 header length H in bytes
//   H bytes       UTF-8 JSON header (see below)
//   frames        n_frames x (1 + n_uav x 18) float64: for each frame the
//                 time [s], then for each UAV the 18 `uav_fields`:
//                 pos x y z [m], vel x y z [m/s], roll pitch yaw [rad],
//                 body rates x y z [rad/s], action 0..3 (normalized),
//                 status (0 flying, 1 done, 2 crashed), reward of the decision
// JSON header keys: format, version, n_uav, n_frames, uav_fields, airframe
// {type, body_radius_m, max_speed_mps, max_altitude_m}, episode {sim_dt_s,
// decision_dt_s, record_dt_s, time_limit_s}, scenario {type, seed, start,
// goal, waypoints, heading_rad, clear_radius_m, obstacles [{shape, ...,
// threat_margin_m}]}, formation {shape, spacing_m, offsets}, goals (final
// goal slot per UAV), comm {range_m} (the links the viewer draws), events
// [{t, uav, status, cause}], result {end (success | crash | timeout |
// stopped), time_s, success, uavs_done, uavs_crashed, uavs_timed_out,
// crashes {cause: count}, per UAV: status, cause (none | obstacle | uav |
// ground | altitude | numerical | timeout), done_time_s, path_length_m,
// straight_line_m; bad_actions}.
// Files are written atomically (temporary + rename).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/world.hpp"

namespace coadm::sim {

inline constexpr int kTrajUavFields = 18;
inline constexpr uint32_t kTrajVersion = 1;

struct Trajectory {
  nlohmann::json header;     // everything but the frames
  int n_uav = 0;
  std::vector<double> time;  // (n_frames) [s]
  std::vector<double> data;  // (n_frames x n_uav x 18)

  size_t n_frames() const { return time.size(); }
  const double* uav(size_t frame, int i) const {
    return &data[(frame * static_cast<size_t>(n_uav) + static_cast<size_t>(i)) * kTrajUavFields];
  }
  Eigen::Vector3d pos(size_t frame, int i) const {
    const double* u = uav(frame, i);
    return {u[0], u[1], u[2]};
  }
  Eigen::Vector3d vel(size_t frame, int i) const {
    const double* u = uav(frame, i);
    return {u[3], u[4], u[5]};
  }
  int status(size_t frame, int i) const { return static_cast<int>(uav(frame, i)[16]); }
};

// Records a World's episodes (attach with world.set_observer(&recorder)).
class TrajectoryRecorder : public World::Observer {
 public:
  void on_reset(const World& w) override;
  void on_decision(const World& w) override;
  // The recorded episode so far (complete once the world's episode is over).
  Trajectory trajectory(const World& w) const;

 private:
  void push_frame(const World& w);
  int every_ = 1;
  int64_t last_decision_ = -1;
  int n_uav_ = 0;
  std::vector<double> time_, data_;
};

// Summary of an episode: result block of the header (also `coadm sim` JSON).
nlohmann::json episode_result(const World& w);

void write_trajectory(const std::string& path, const Trajectory& t);
// Throws UserError naming the file and what is wrong (magic, version, sizes).
Trajectory read_trajectory(const std::string& path);

}  // namespace coadm::sim
