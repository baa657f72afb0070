// The swarm's communication network (DESIGN.md section 1): at every decision
// each UAV broadcasts its sensed position and velocity; UAV i holds about UAV
// j the packet j sent comm.latency_decisions decisions ago, delivered when
// both are linked (not crashed, not removed), their true distance is under
// comm.range_m and the packet is not lost (comm.packet_loss). What i holds
// stays until a newer packet arrives; sim/sensing.hpp drops stale ones.
//
//   CommNetwork net(cfg.comm, n);
//   net.reset();                                         // new episode
//   net.exchange(pos, vel, linked, t, noise, scale, rng);  // once per decision
//   const CommNetwork::Packet& p = net.held(i, j);
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "core/rng.hpp"
#include "sim/config.hpp"

namespace coadm::sim {

class CommNetwork {
 public:
  struct Packet {
    Eigen::Vector3d pos = Eigen::Vector3d::Zero();  // sender's sensed position [m]
    Eigen::Vector3d vel = Eigen::Vector3d::Zero();  // sender's sensed velocity [m/s]
    double time_s = -1e9;                           // when it was sensed; see received()
    bool received() const { return time_s > -1e8; }
  };

  CommNetwork(const CommConfig& cfg, int n_uav);

  // Forgets every packet (a new episode).
  void reset();

  // One decision's broadcast and delivery. pos, vel: the UAVs' true states (n);
  // linked[j] != 0: UAV j sends and receives; time_s: now. Each broadcast
  // carries the sensor noise (noise sigmas x noise_scale; 0: none), drawn from
  // rng in UAV order before the packet-loss draws.
  void exchange(std::span<const Eigen::Vector3d> pos, std::span<const Eigen::Vector3d> vel,
                std::span<const uint8_t> linked, double time_s, const NoiseConfig& noise,
                double noise_scale, Rng& rng);

  // The last packet UAV i holds from UAV j.
  const Packet& held(int i, int j) const { return held_[index(i, j)]; }
  // i and j were in range of each other and linked at the last exchange
  // (whether or not the packet got through).
  bool adjacent(int i, int j) const { return adjacency_[index(i, j)] != 0; }
  int n_uav() const { return n_; }

 private:
  size_t index(int i, int j) const {
    return static_cast<size_t>(i) * static_cast<size_t>(n_) + static_cast<size_t>(j);
  }

  CommConfig cfg_;
  int n_ = 0;
  std::vector<Packet> held_;                // [i * n + j]: what i holds about j
  std::vector<std::vector<Packet>> ring_;   // (latency + 1) x n broadcasts
  int head_ = 0;                            // the newest broadcast in ring_
  std::vector<uint8_t> adjacency_;          // (n x n)
};

}  // namespace coadm::sim
