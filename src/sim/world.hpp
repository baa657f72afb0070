// One simulated world: a swarm of n UAVs of one airframe in one scenario.
//
//   World w(config, seed);
//   w.reset();                       // new scenario drawn from the world's RNG
//   while (!w.episode_over()) {
//     ... fill actions (n x 4) from policies on w.observation(i) ...
//     w.step(actions);               // one decision period (decision_dt)
//   }
//
// A decision advances decision_dt / sim_dt physics steps; controllers,
// dynamics, collision and goal checks run every physics step; observations,
// rewards and the communication graph update once per decision. Nothing is
// allocated inside step(); buffers are sized at construction. Observations
// and state can be written straight into external batch buffers (bind()).
//
// World owns the episode's lifecycle, the physics and the events (crashes,
// arrivals, the episode's end) and composes the rest, each in its own file:
// the communication network (sim/comm.hpp), what each UAV senses with its
// centre estimate and waypoint (sim/sensing.hpp), the parked UAVs' controller
// (sim/parking.hpp), the reward inputs (sim/reward_input.hpp) and terms
// (sim/reward.hpp), the observation and global-state encoders
// (sim/observation.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/rng.hpp"
#include "sim/comm.hpp"
#include "sim/config.hpp"
#include "sim/fixedwing.hpp"
#include "sim/multirotor.hpp"
#include "sim/observation.hpp"
#include "sim/policy.hpp"
#include "sim/reward.hpp"
#include "sim/scenario.hpp"
#include "sim/sensing.hpp"

namespace coadm::sim {

enum class UavStatus : uint8_t { kFlying = 0, kDone = 1, kCrashed = 2 };
// kGeofence: left the flight area's lateral bounds (ScenarioConfig::geofence_m).
enum class CrashCause : uint8_t { kNone = 0, kObstacle, kUav, kGround, kAltitude, kNumerical, kGeofence };
inline constexpr int kNumCrashCauses = 7;
enum class EpisodeEnd : uint8_t { kRunning = 0, kSuccess, kCrash, kTimeout, kStopped };
const char* to_string(UavStatus s);
const char* to_string(CrashCause c);
// The crash causes in their enum order, kNone left out: the one list every
// file's crash columns follow (episodes.csv, aggregate.csv, eval.csv, train_log.csv).
const std::vector<std::string>& crash_cause_names();
const char* to_string(EpisodeEnd e);

// Something that happened to one UAV.
struct UavEvent {
  double time_s;
  int uav;
  UavStatus status;  // kDone or kCrashed
  CrashCause cause;
};

// Mutable state of a world, struct of arrays over UAVs (index i).
struct WorldState {
  double time_s = 0.0;
  int64_t step = 0;       // physics steps this episode
  int64_t decision = 0;   // decisions this episode
  EpisodeEnd end = EpisodeEnd::kRunning;

  // Airframe-specific dynamic state (only one of the two is used).
  std::vector<MultirotorState> mr;            // (n)
  std::vector<MultirotorControllerState> mrc; // (n)
  std::vector<MultirotorCommand> mr_cmd;      // (n) held over the decision
  std::vector<FixedWingState> fw;             // (n)
  std::vector<FixedWingCommand> fw_cmd;       // (n)

  // Common kinematics, refreshed after every physics step.
  std::vector<Eigen::Vector3d> pos;    // (n) [m] world
  std::vector<Eigen::Vector3d> vel;    // (n) [m/s] world
  std::vector<Eigen::Vector3d> rpy;    // (n) [rad]
  std::vector<Eigen::Vector3d> omega;  // (n) [rad/s] body rates (fixed-wing: Euler rates)

  std::vector<UavStatus> status;       // (n)
  std::vector<CrashCause> cause;       // (n)
  std::vector<double> done_time_s;     // (n) time the UAV reached its goal or crashed
  std::vector<double> path_length_m;   // (n) flown distance
  std::vector<double> goal_dist_m;     // (n) distance to goal slot at the last decision
  std::vector<double> clearance_m;     // (n) clearance to the nearest obstacle or UAV at the
                                       //     last decision (infinity when nothing is sensed
                                       //     or the UAV was not flying during it)
  // Decentralized mission state: what each UAV believes (sim/observation.hpp).
  std::vector<Eigen::Vector3d> centre_estimate;  // (n) [m] UAV i's estimate c_i of the
                                                 //     formation centre at the last decision
  std::vector<int> waypoint;                     // (n) index of UAV i's current target in
                                                 //     scenario.waypoints (switched by its own c_i)
  std::vector<float> action;           // (n x 4) last applied, sanitized actions
  std::vector<float> reward;           // (n) reward of the last decision
  std::vector<float> reward_terms;     // (n x kNumRewardTerms) its weighted terms
  float team_reward = 0.0f;            // swarm-level reward of the last decision: what the
                                       // team reward r_tot holds beyond the UAVs' own rewards
  std::array<float, kNumTeamTerms> team_terms{};  // its weighted terms (TeamTerm order)
  std::vector<uint8_t> just_finished;  // (n) status changed during the last decision
  std::vector<UavEvent> events;        // this episode, in time order
  int bad_actions = 0;                 // NaN/Inf actions replaced by 0 this episode
  int numerical_failures = 0;          // numerical blow-ups this episode (the first ends it)
  double noise_scale = 1.0;            // this episode's sensor-noise scale

};

class World {
 public:
  World(const WorldConfig& config, uint64_t seed);
  ~World();

  // Starts the next episode on a scenario seed drawn from the world's RNG.
  void reset();
  // Starts an episode on the given scenario seed (evaluation, replays).
  void reset(uint64_t scenario_seed);

  // One decision: actions is n x 4 in [-1, 1] (row i for UAV i; rows of UAVs
  // that are not flying are ignored). Must not be called once episode_over().
  void step(std::span<const float> actions);

  // Advances physics only (controllers, dynamics, collisions, goals) by n
  // simulation steps with the commands of the last decision, without
  // sensing or rewards. For benchmarks and replays; step() is the normal API.
  void simulate(int physics_steps);

  bool episode_over() const { return state_.end != EpisodeEnd::kRunning; }
  EpisodeEnd episode_end() const { return state_.end; }

  // Current observations (after reset/step).
  Observation observation(int uav) const;
  std::span<const float> features() const { return obs_; }         // n x layout().size
  std::span<const float> global_state() const { return gstate_; }  // layout().global_size
  // Redirect observation and global-state output into external buffers of
  // the right sizes (e.g. a VecEnv batch); pass empty spans to undo.
  void bind(std::span<float> obs, std::span<float> global_state);

  const WorldConfig& config() const { return cfg_; }
  const ObsLayout& layout() const { return layout_; }
  const Scenario& scenario() const { return *scenario_; }
  const WorldState& state() const { return state_; }
  int n_uav() const { return n_; }
  int substeps() const { return substeps_; }
  uint64_t scenario_seed() const { return scenario_->seed; }
  PolicySpec policy_spec() const;
  // World-frame formation offsets d_i (rotated to the formation heading).
  const std::vector<Eigen::Vector3d>& offsets() const { return offsets_; }
  // Position of UAV i's goal slot at the final goal.
  Eigen::Vector3d final_goal(int uav) const;
  // Ground truth, for the global state, rewards and evaluation only (never
  // for a UAV's observation): the true formation slot of UAV i (true centre
  // + offset) and the true formation centre, the mean of p_j - d_j over the
  // UAVs not crashed (removed ones at their goal slot).
  Eigen::Vector3d slot(int uav) const;
  Eigen::Vector3d swarm_centre() const;
  // UAV i takes part in collisions, communication and the others' rewards
  // (flying, or done and held at its goal).
  bool uav_present(int i) const;

  // Numerical blow-ups over the world's lifetime (state().numerical_failures
  // counts this episode's). A blow-up is a UAV whose state became non-finite
  // or ran away (|p| > 1e7 m) in a physics step, or a non-finite value found
  // in the observation, global-state or reward output. The UAV crashes with
  // CrashCause::kNumerical frozen at its last finite position, the episode
  // ends at once (EpisodeEnd::kCrash, whatever end_on_crash says; VecEnv then
  // resets the world) and every output stays finite (non-finite values are
  // replaced by 0).
  int numerical_failures() const { return numerical_failures_; }

  // Obstacle count of the scenarios generated from the next reset on (a
  // curriculum over obstacle density; the episode under way keeps its own).
  // Throws UserError below 0.
  void set_obstacle_count(int obstacles);
  int obstacle_count() const { return cfg_.scenario.obstacles; }

  // The communication network at the last decision (what each UAV holds).
  const CommNetwork& comm() const { return *comm_; }
  // Ground truth: the nearest of the obstacles UAV uav sensed at the last
  // decision, from its true position (obstacle < 0: none in range).
  const geom::Nearest& nearest_obstacle(int uav) const { return sensing_->nearest(uav); }

  // Called after every decision (and once after reset) with the world, for
  // recording; at most one observer.
  struct Observer {
    virtual ~Observer() = default;
    virtual void on_reset(const World& w) = 0;
    virtual void on_decision(const World& w) = 0;
  };
  void set_observer(Observer* o) { observer_ = o; }

 private:
  void start_episode(uint64_t scenario_seed);
  void physics_step();
  void sync_kinematics(int i, bool with_attitude = true);
  void check_events(int i);
  void finish_decision();
  void update_comm();
  void sense_all(bool advance_waypoint);  // advance: at a decision (not at reset)
  void compute_rewards();
  void write_global_state();
  bool diverged(int i) const;     // non-finite or runaway state
  void numerical_failure(int i, const Eigen::Vector3d& last_pos);
  int sanitize_outputs();  // non-finite output values replaced by 0

  WorldConfig cfg_;
  int n_ = 0, substeps_ = 1;
  DoneMode done_mode_ = DoneMode::kHold;
  ObsLayout layout_;
  std::unique_ptr<MultirotorModel> mr_model_;
  std::unique_ptr<Scenario> scenario_;
  std::vector<Eigen::Vector3d> slots_formation_;  // formation frame
  std::vector<Eigen::Vector3d> offsets_;          // world frame
  WorldState state_;
  Rng rng_;        // draws scenario seeds
  Rng noise_rng_;  // sensor noise and packet loss, reseeded per episode
  int numerical_failures_ = 0;
  Observer* observer_ = nullptr;

  // Observation buffers (own or bound).
  std::vector<float> obs_own_, gstate_own_;
  std::span<float> obs_, gstate_;
  std::unique_ptr<CommNetwork> comm_;
  std::unique_ptr<Sensing> sensing_;
  std::vector<uint8_t> linked_;                  // (n) communication: sends and receives
  std::vector<Eigen::Vector3d> scratch_others_;  // reward: other UAVs present
  std::vector<uint8_t> team_present_, team_crashed_;  // (n) team reward inputs
  std::vector<double> team_x_, team_y_;            // (n(n-1)/2) pairwise distances
  std::vector<GlobalUavState> global_in_;        // (n) global state: ground truth

  friend struct WorldTestAccess;  // tests/support/world_test_access.hpp
};

}  // namespace coadm::sim
