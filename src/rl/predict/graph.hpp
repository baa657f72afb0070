// Environment-information graphs for the prediction network (DESIGN.md
// section 5, the paper's section 3.4, Eq. 4): what one UAV knows at one
// decision, as a graph, and a window of the last T of them. Torch-free: the
// edges, the onboard module and the learner build the same graphs from the
// UAV's own view (sim::LocalView), so the predictor runs decentralized.
//
// Nodes (N = uavs + obstacles), fixed slots:
//   0 .. uavs-1      UAV nodes in the order of UAV index (the paper's "feature
//                    matrix X in the order of index"): the UAV itself at its
//                    own index, the neighbours it hears over the communication
//                    graph (their last packet: latency, loss and max age as
//                    the world delivers them) at theirs; absent otherwise.
//   uavs .. N-1      the nearest sensed obstacles (closest surface point),
//                    nearest first, tracked across frames by obstacle index.
// Features of a node (NodeFeature, kSize floats), in the formation frame F
// (x along the mission's formation heading, y left, z up; fixed for an
// episode, so the frames of a window compare directly):
//   kPos  3  position relative to the UAV's own (sensed) position at that
//            frame / GraphScale::position_m (clipped to +-3)
//   kVel  3  velocity (world, not relative) / speed_mps (obstacles: 0)
//   kAcc  3  velocity change since the node's previous frame / decision dt
//            / accel_mps2 (0 on a node's first frame; clipped to +-3)
//   kRate 3  angular velocity / rate_rps: the UAV's own body rates; for a
//            neighbour the turn rate of its velocity, (v x a) / |v|^2; 0 for
//            obstacles (clipped to +-3)
//   kType 3  one-hot: self, other UAV, obstacle
// Edges (Eq. 4's association probabilities): present nodes i != j closer
// than GraphScale::edge_range_m are joined with weight
//   q_ij = exp(-d_ij^2 / (2 sigma^2)),  sigma = edge_range_m / 2,
// and the frame carries the normalized adjacency of the graph convolution
//   A_hat = D^-1/2 (A + I) D^-1/2,  D_ii = sum_j (A + I)_ij,
// over the present nodes only: an absent node has a zero row and column (no
// self loop), so padding never mixes into a present node.
//
// Prediction target (horizon H decisions): for a node present at t and at
// t + H (same UAV index or obstacle index), its displacement and velocity
// change in the formation frame, normalized:
//   [ (p(t+H) - p(t)) / position_m, (v(t+H) - v(t)) / speed_mps ]  (kTargetSize)
// The constant-velocity reference predicts [ v(t) H dt / position_m, 0 ].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "sim/config.hpp"
#include "sim/policy.hpp"

namespace coadm::rl::predict {

struct NodeFeature {
  static constexpr int kPos = 0;   // 3
  static constexpr int kVel = 3;   // 3
  static constexpr int kAcc = 6;   // 3
  static constexpr int kRate = 9;  // 3
  static constexpr int kType = 12;  // 3: self, uav, obstacle
  static constexpr int kSize = 15;
};
inline constexpr int kTargetSize = 6;  // displacement (3), velocity change (3)

struct GraphShape {
  int uavs = 7;       // UAV nodes (the swarm size)
  int obstacles = 4;  // obstacle nodes
  int window = 8;     // T frames
  int nodes() const { return uavs + obstacles; }
  size_t frame_floats() const { return static_cast<size_t>(nodes() * NodeFeature::kSize); }
  bool operator==(const GraphShape&) const = default;
};

// Normalization and edge range, from the world the UAV flies in.
struct GraphScale {
  double position_m = 15.0;    // communication range
  double speed_mps = 1.0;      // airframe's max speed
  double accel_mps2 = 1.0;     // max speed per second
  double rate_rps = 1.0;       // airframe's max angular rate
  double edge_range_m = 15.0;  // epsilon of Eq. 4: the communication range
  double decision_dt_s = 0.1;
};
GraphScale graph_scale(const sim::WorldConfig& cfg);
nlohmann::json to_json(const GraphScale& s);
// Throws UserError naming origin on a missing or non-positive field.
GraphScale graph_scale_from_json(const nlohmann::json& j, const std::string& origin);

// Formation frame -> world (rotation about z by +heading); the inverse of the
// frame the features are written in.
Eigen::Vector3d formation_to_world(const Eigen::Vector3d& v, double heading);

// One frame: features, presence, identity and normalized adjacency.
struct GraphFrame {
  std::vector<float> x;     // N x kSize
  std::vector<float> mask;  // N: 1 present
  std::vector<float> adj;   // N x N, A_hat (row-major)
  std::vector<int> ids;     // N: UAV index or obstacle index, -1 absent
  std::vector<Eigen::Vector3d> pos;  // N: world position [m] (for targets)
  std::vector<Eigen::Vector3d> vel;  // N: world velocity [m/s]
  double time_s = 0.0;
};

// Normalized adjacency of the present nodes: weights (N x N, symmetric, zero
// diagonal; entries of absent nodes ignored) -> A_hat (see above).
void normalize_adjacency(std::span<const float> weights, std::span<const float> mask, int nodes,
                         std::span<float> adj_hat);

// Association weight of two nodes d metres apart (0 at or beyond the range).
double association_weight(double distance_m, double edge_range_m);

// The model input of a window whose frames are `frames` (oldest first, at most
// T; fewer are padded at the front with empty frames, all nodes absent):
// x (T x N x kSize), adj (T x N x N), mask (T x N).
void write_window(std::span<const GraphFrame* const> frames, const GraphShape& shape,
                  std::span<float> x, std::span<float> adj, std::span<float> mask);

// Builds one UAV's frames from its view, one per decision: keeps each UAV
// node's previous velocity (by index) for the acceleration feature. Building
// into a frame of the same shape allocates nothing.
class GraphBuilder {
 public:
  GraphBuilder(const GraphShape& shape, const GraphScale& scale);
  const GraphShape& shape() const { return shape_; }
  const GraphScale& scale() const { return scale_; }
  // Start of an episode: no previous velocities.
  void reset();
  // The frame of this decision from the UAV's own view.
  void build(const sim::LocalView& view, GraphFrame& out);

 private:
  GraphShape shape_;
  GraphScale scale_;
  std::vector<Eigen::Vector3d> prev_vel_;  // per UAV index, formation frame [m/s]
  std::vector<uint8_t> prev_ok_;
  std::vector<uint8_t> seen_;   // scratch: UAV nodes present in the frame being built
  std::vector<float> weights_;  // N x N scratch
};

// A builder and the window of the last T frames (onboard and edges).
class GraphHistory {
 public:
  GraphHistory(const GraphShape& shape, const GraphScale& scale);
  const GraphShape& shape() const { return builder_.shape(); }
  void reset();
  void push(const sim::LocalView& view);
  int frames() const { return static_cast<int>(frames_.size()); }
  const GraphFrame& latest() const { return frames_.back(); }
  void window(std::span<float> x, std::span<float> adj, std::span<float> mask) const;

 private:
  GraphBuilder builder_;
  std::deque<GraphFrame> frames_;
  GraphFrame spare_;
  mutable std::vector<const GraphFrame*> ptrs_;
};

// Target of every node of `now` against the frame H decisions later
// (kTargetSize floats per node; mask 1 where the node is present in both).
void prediction_target(const GraphFrame& now, const GraphFrame& later, const GraphShape& shape,
                       const GraphScale& scale, std::span<float> target, std::span<float> mask);
// The constant-velocity reference prediction for `now` over `horizon` decisions.
void constant_velocity_prediction(const GraphFrame& now, const GraphShape& shape,
                                  const GraphScale& scale, int horizon, std::span<float> out);

// Windows with targets, for training and tests: per sample x, adj, mask
// (as write_window), target and target mask (N x kTargetSize, N), and the
// constant-velocity prediction (N x kTargetSize).
struct PredictionSamples {
  GraphShape shape;
  int horizon = 1;
  size_t capacity = 0;  // 0: unbounded; else a FIFO ring: new samples overwrite the oldest
  size_t count = 0;     // samples held (at most capacity)
  size_t next = 0;      // ring slot the next sample goes to (capacity > 0)
  std::vector<float> x, adj, mask, target, target_mask, constant_velocity;
  size_t x_size() const { return static_cast<size_t>(shape.window) * shape.frame_floats(); }
  size_t adj_size() const {
    return static_cast<size_t>(shape.window * shape.nodes() * shape.nodes());
  }
  size_t mask_size() const { return static_cast<size_t>(shape.window * shape.nodes()); }
  size_t target_size() const { return static_cast<size_t>(shape.nodes() * kTargetSize); }
  // Every sample of one UAV's flight (or a piece of it): frame t's window
  // against frame t + horizon, for each t >= first with a later frame (frames
  // before `first` are only the history of the first windows).
  void add_episode(std::span<const GraphFrame> episode, const GraphScale& scale, int first = 0);
};

}  // namespace coadm::rl::predict
