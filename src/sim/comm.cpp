#include "sim/comm.hpp"

#include <algorithm>

namespace coadm::sim {

CommNetwork::CommNetwork(const CommConfig& cfg, int n_uav)
    : cfg_(cfg),
      n_(n_uav),
      held_(static_cast<size_t>(n_uav) * static_cast<size_t>(n_uav)),
      ring_(static_cast<size_t>(cfg.latency_decisions + 1), std::vector<Packet>(static_cast<size_t>(n_uav))),
      adjacency_(static_cast<size_t>(n_uav) * static_cast<size_t>(n_uav)) {}

void CommNetwork::reset() {
  std::fill(held_.begin(), held_.end(), Packet{});
  for (auto& broadcast : ring_) std::fill(broadcast.begin(), broadcast.end(), Packet{});
  std::fill(adjacency_.begin(), adjacency_.end(), uint8_t{0});
  head_ = 0;
}

void CommNetwork::exchange(std::span<const Eigen::Vector3d> pos, std::span<const Eigen::Vector3d> vel,
                           std::span<const uint8_t> linked, double time_s, const NoiseConfig& noise,
                           double noise_scale, Rng& rng) {
  const int depth = static_cast<int>(ring_.size());
  head_ = (head_ + 1) % depth;
  std::vector<Packet>& sent = ring_[static_cast<size_t>(head_)];
  for (int j = 0; j < n_; ++j) {
    const auto uj = static_cast<size_t>(j);
    sent[uj].pos = pos[uj];
    sent[uj].vel = vel[uj];
    if (noise_scale > 0) {
      for (int a = 0; a < 3; ++a) {
        sent[uj].pos(a) += rng.normal(0.0, noise.pos_sigma_m * noise_scale);
        sent[uj].vel(a) += rng.normal(0.0, noise.vel_sigma_mps * noise_scale);
      }
    }
    sent[uj].time_s = time_s;
  }
  // The oldest broadcast in the ring is `latency` decisions old.
  const std::vector<Packet>& delayed = ring_[static_cast<size_t>((head_ + 1) % depth)];
  const double range2 = cfg_.range_m * cfg_.range_m;
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      uint8_t& adj = adjacency_[index(i, j)];
      adj = 0;
      if (i == j || !linked[static_cast<size_t>(i)] || !linked[static_cast<size_t>(j)]) continue;
      if ((pos[static_cast<size_t>(i)] - pos[static_cast<size_t>(j)]).squaredNorm() >= range2) continue;
      adj = 1;
      if (cfg_.packet_loss > 0 && rng.uniform() < cfg_.packet_loss) continue;
      if (delayed[static_cast<size_t>(j)].received()) held_[index(i, j)] = delayed[static_cast<size_t>(j)];
    }
  }
}

}  // namespace coadm::sim
