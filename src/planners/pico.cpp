#include "planners/pico.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <utility>

#include "core/error.hpp"
#include "sim/actions.hpp"

namespace coadm::planners {

namespace {

using SmallMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                               kMaxFormationPoints, kMaxFormationPoints>;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxFormationPoints, 1>;

// Heading-error gain of sim::action_from_velocity for the fixed-wing [1/s]:
// a heading error e becomes the turn-rate command e * gain (then clamped).
constexpr double kFixedWingHeadingGain = 1.0;
// Width of the pseudo-Huber progress penalty (relative to the reach R).
constexpr double kProgressHuber = 0.05;

// Normalized-Laplacian formation similarity with a cached desired formation
// (see formation_similarity_cost in the header for the formulas).
class FormationSimilarity {
 public:
  void set_desired(std::span<const Vector3d> desired, double sigma) {
    n_ = static_cast<int>(desired.size());
    COADM_CHECK(n_ <= kMaxFormationPoints, "too many points for the formation similarity");
    sigma2_ = sigma * sigma;
    if (n_ < 2) return;
    compute(desired, d_);
    s_desired_ = d_.s;
  }
  int size() const { return n_; }

  // F(actual, desired); grad (empty or n entries) receives dF/dx_i.
  double eval(std::span<const Vector3d> x, std::span<Vector3d> grad) {
    COADM_CHECK(static_cast<int>(x.size()) == n_, "formation sizes differ");
    for (auto& g : grad) g.setZero();
    if (n_ < 2) return 0.0;
    compute(x, a_);
    const int n = n_;
    // L(x) - L(y) = S(y) - S(x) off the diagonal (both diagonals are 1).
    SmallMat& e = e_;
    e = s_desired_ - a_.s;
    double f = 0.0;
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) f += e(i, j) * e(i, j);
    }
    if (grad.empty()) return f;

    // Backward pass: G = dF/dS = -2 E; S_ij = g_i A_ij g_j with g_i = deg_i^-1/2.
    //   dF/da_ij (one pair, both entries) = 2 G_ij g_i g_j + c_i + c_j,
    //   c_i = -1/2 g_i^3 h_i,  h_i = 2 sum_k G_ik A_ik g_k.
    SmallVec c(n);
    for (int i = 0; i < n; ++i) {
      double h = 0.0;
      for (int k = 0; k < n; ++k) h += -2.0 * e(i, k) * a_.a(i, k) * a_.g(k);
      h *= 2.0;
      c(i) = -0.5 * a_.g(i) * a_.g(i) * a_.g(i) * h;
    }
    // dF/dr_ij through A_ij = exp(-r^2 / sigma^2), then r_ij = d_ij / mu.
    SmallMat& w = w_;
    w.setZero(n, n);
    double sum_wd = 0.0;
    for (int j = 1; j < n; ++j) {
      for (int i = 0; i < j; ++i) {
        const double df_da = -4.0 * e(i, j) * a_.g(i) * a_.g(j) + c(i) + c(j);
        const double r = a_.d(i, j) * a_.inv_mu;
        w(i, j) = df_da * (-2.0 * r / sigma2_) * a_.a(i, j);
        sum_wd += w(i, j) * a_.d(i, j);
      }
    }
    const double pairs = 0.5 * n * (n - 1);
    const double common = sum_wd * a_.inv_mu * a_.inv_mu / pairs;
    for (int j = 1; j < n; ++j) {
      for (int i = 0; i < j; ++i) {
        if (a_.d(i, j) <= 1e-12) continue;
        const double df_dd = w(i, j) * a_.inv_mu - common;
        const Vector3d dir = (x[static_cast<size_t>(i)] - x[static_cast<size_t>(j)]) / a_.d(i, j);
        grad[static_cast<size_t>(i)] += df_dd * dir;
        grad[static_cast<size_t>(j)] -= df_dd * dir;
      }
    }
    return f;
  }

 private:
  struct Graph {
    SmallMat d, a, s;  // distances, edge weights, D^-1/2 A D^-1/2
    SmallVec g;        // deg^-1/2
    double inv_mu = 0.0;
  };

  void compute(std::span<const Vector3d> x, Graph& gr) const {
    const int n = n_;
    gr.d.setZero(n, n);
    gr.a.setZero(n, n);
    gr.s.resize(n, n);
    gr.g.resize(n);
    double sum = 0.0;
    for (int j = 1; j < n; ++j) {
      for (int i = 0; i < j; ++i) {
        const double dij = (x[static_cast<size_t>(i)] - x[static_cast<size_t>(j)]).norm();
        gr.d(i, j) = gr.d(j, i) = dij;
        sum += dij;
      }
    }
    const double mu = sum / (0.5 * n * (n - 1));
    gr.inv_mu = mu > 1e-12 ? 1.0 / mu : 0.0;
    // A_ij = exp(-(d_ij / mu)^2 / sigma^2).
    for (int j = 1; j < n; ++j) {
      for (int i = 0; i < j; ++i) {
        const double r = gr.d(i, j) * gr.inv_mu;
        gr.a(i, j) = gr.a(j, i) = std::exp(-r * r / sigma2_);
      }
    }
    for (int i = 0; i < n; ++i) {
      const double deg = gr.a.col(i).sum();
      gr.g(i) = deg > 1e-300 ? 1.0 / std::sqrt(deg) : 0.0;
    }
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) gr.s(i, j) = gr.g(i) * gr.a(i, j) * gr.g(j);
    }
  }

  int n_ = 0;
  double sigma2_ = 1.0;
  SmallMat s_desired_;
  Graph d_, a_;
  SmallMat e_, w_;
};

// The hinge penalty h(c) = max(0, (d - c) / d)^2 and its derivative dh/dc.
inline double hinge(double c, double d, double& dh_dc) {
  if (c >= d) {
    dh_dc = 0.0;
    return 0.0;
  }
  const double e = (d - c) / d;
  dh_dc = -2.0 * e / d;
  return e * e;
}

// Threat-zone barrier of the penetration e = -c / margin (0 at the zone's edge,
// 1 at contact): b(e) = e^2 / (1 - 0.9 e), 10 at contact, continued linearly
// beyond; db receives db/de.
inline double threat_barrier(double e, double& db) {
  const double ec = std::min(e, 1.0);
  const double den = 1.0 - 0.9 * ec;
  const double b = ec * ec / den;
  db = (2.0 * ec * den + 0.9 * ec * ec) / (den * den);
  return e > 1.0 ? b + db * (e - 1.0) : b;
}

nlopt::algorithm algorithm_from_name(const std::string& s) {
  static const std::pair<const char*, nlopt::algorithm> kNames[] = {
      {"LD_LBFGS", nlopt::LD_LBFGS},
      {"LD_SLSQP", nlopt::LD_SLSQP},
      {"LD_MMA", nlopt::LD_MMA},
      {"LD_CCSAQ", nlopt::LD_CCSAQ},
      {"LD_TNEWTON_PRECOND_RESTART", nlopt::LD_TNEWTON_PRECOND_RESTART},
      {"LN_BOBYQA", nlopt::LN_BOBYQA},
      {"LN_COBYLA", nlopt::LN_COBYLA},
      {"LN_SBPLX", nlopt::LN_SBPLX},
      {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD}};
  for (const auto& [name, a] : kNames) {
    if (s == name) return a;
  }
  throw UserError("pico: unknown NLopt algorithm '" + s + "'");
}

const std::vector<std::string>& algorithm_names() {
  static const std::vector<std::string> kList = {
      "LD_LBFGS",  "LD_SLSQP",  "LD_MMA",   "LD_CCSAQ",     "LD_TNEWTON_PRECOND_RESTART",
      "LN_BOBYQA", "LN_COBYLA", "LN_SBPLX", "LN_NELDERMEAD"};
  return kList;
}

}  // namespace

// ---- Formation similarity --------------------------------------------------

double formation_similarity_cost(std::span<const Vector3d> actual,
                                 std::span<const Vector3d> desired, double sigma,
                                 std::span<Vector3d> grad_actual) {
  COADM_CHECK(actual.size() == desired.size(), "actual and desired formations differ in size");
  COADM_CHECK(grad_actual.empty() || grad_actual.size() == actual.size(),
              "gradient must be empty or one entry per point");
  COADM_CHECK(sigma > 0, "sigma must be positive");
  FormationSimilarity f;
  f.set_desired(desired, sigma);
  return f.eval(actual, grad_actual);
}

double formation_similarity_cost(std::span<const Vector3d> actual,
                                 std::span<const Vector3d> desired) {
  return formation_similarity_cost(actual, desired, PicoParams{}.sigma, {});
}

// ---- Parameters ------------------------------------------------------------

void PicoParams::read(YamlMap& m) {
  m.get("segments", segments, Range{1, 64});
  m.get("horizon_range_frac", horizon_range_frac, Positive{});
  m.get("replan_every", replan_every, Range{1, 1000});
  m.get("w_formation", w_formation, NonNegative{});
  m.get("w_obstacle", w_obstacle, NonNegative{});
  m.get("w_threat", w_threat, NonNegative{});
  m.get("w_separation", w_separation, NonNegative{});
  m.get("w_smooth", w_smooth, NonNegative{});
  m.get("w_progress", w_progress, Positive{});
  m.get("w_speed", w_speed, NonNegative{});
  m.get("formation_fade", formation_fade, NonNegative{});
  m.get("sigma", sigma, Positive{});
  m.get("safe_frac", safe_frac, Positive{});
  m.get("separation_frac", separation_frac, Positive{});
  m.get("cruise_frac", cruise_frac, Range{0.05, 1.0});
  m.get("min_altitude_m", min_altitude_m, NonNegative{});
  m.get("go_around_frac", go_around_frac, NonNegative{});
  m.get("yaw_gain", yaw_gain, NonNegative{});
  m.get("velocity_tau_s", velocity_tau_s, NonNegative{});
  m.get_choice("algorithm", algorithm, algorithm_names());
  m.get("max_evals", max_evals, Range{1, 100000});
  m.get("max_time_ms", max_time_ms, NonNegative{});
  m.get("xtol_rel", xtol_rel, NonNegative{});
  m.get("seed_fan", seed_fan, Range{1, 99});
  m.get("seed_fan_deg", seed_fan_deg, Range{0, 180});
  m.get("seed_slow_frac", seed_slow_frac, Range{0, 1});
}

// ---- The per-decision optimization problem ---------------------------------

struct PicoPolicy::Problem {
  bool fixedwing = false;
  int H = 0;        // segments
  double dt = 0.0;  // segment length [s]
  double T = 0.0;   // horizon [s]
  Vector3d p0 = Vector3d::Zero(), v0 = Vector3d::Zero(), goal = Vector3d::Zero();
  double psi0 = 0.0;  // fixed-wing heading [rad]
  // Airframe limits.
  double vmax = 0.0, vmin = 0.0, climb = 0.0, descent = 0.0, wmax = 0.0;  // [m/s], [rad/s]
  double body = 0.0, max_alt = 0.0;
  double lag_a = 0.0, lag_b = 0.0;  // multi-rotor velocity-lag factors (see cost())
  // Scales of the cost terms.
  double cruise = 0.0, spacing = 0.0, d_safe = 0.0, d_sep = 0.0, reach = 0.0;
  std::vector<Vector3d> carrot;  // (H) progress targets at the segment ends [m]
  bool goal_in_reach = false;
  bool go_around = false;  // fixed-wing: goal inside a turning circle, fly on first
  // Neighbours predicted at the segment ends: nbr[(k - 1) * m + j], k = 1..H.
  int m = 0;
  std::vector<Vector3d> nbr;
  // Obstacles the horizon can reach, with their threat margins.
  const geom::ObstacleField* field = nullptr;
  std::vector<int> obs;
  std::vector<double> obs_margin;
  bool use_shape = false;
  double formation_scale = 1.0;  // fades the formation term near the goal
  FormationSimilarity shape;
  std::vector<Vector3d> desired;
  // Work buffers of one evaluation.
  std::vector<Vector3d> u, w, p, gp, gu, pts, gpts;
  std::vector<double> psi, gpsi;
};

PicoPolicy::PicoPolicy(PicoParams p) : p_(std::move(p)), prob_(std::make_unique<Problem>()) {
  algorithm_ = static_cast<int>(algorithm_from_name(p_.algorithm));
  const unsigned n = static_cast<unsigned>(plan_size());
  opt_ = std::make_unique<nlopt::opt>(static_cast<nlopt::algorithm>(algorithm_), n);
  opt_->set_min_objective(&PicoPolicy::nlopt_objective, this);
  opt_->set_maxeval(p_.max_evals);
  if (p_.xtol_rel > 0) opt_->set_xtol_rel(p_.xtol_rel);
  if (p_.max_time_ms > 0) opt_->set_maxtime(1e-3 * p_.max_time_ms);
  x_.resize(n);
  lb_.resize(n);
  ub_.resize(n);
  best_x_.resize(n);
  Problem& pr = *prob_;
  const size_t h = static_cast<size_t>(p_.segments);
  pr.u.resize(h);
  pr.w.resize(h);
  pr.gu.resize(h);
  pr.psi.resize(h);
  pr.gpsi.resize(h);
  pr.p.resize(h + 1);
  pr.gp.resize(h + 1);
  pr.pts.reserve(kMaxFormationPoints);
  pr.gpts.reserve(kMaxFormationPoints);
  pr.desired.reserve(kMaxFormationPoints);
}

PicoPolicy::~PicoPolicy() = default;

void PicoPolicy::configure(const sim::PolicySpec& spec) {
  Policy::configure(spec);
  memory_.assign(static_cast<size_t>(std::max(spec.n_uav, 0)), Memory{});
  for (Memory& m : memory_) m.plan.assign(static_cast<size_t>(plan_size()), 0.0);
}

void PicoPolicy::reset(int uav, std::span<float> recurrent) {
  Policy::reset(uav, recurrent);
  if (uav >= 0 && static_cast<size_t>(uav) < memory_.size()) {
    memory_[static_cast<size_t>(uav)].has_plan = false;
    memory_[static_cast<size_t>(uav)].since_replan = 0;
  }
}

void PicoPolicy::prepare(const sim::LocalView& v) {
  Problem& pr = *prob_;
  const sim::AirframeParams& af = *v.airframe;
  pr.fixedwing = af.type == sim::AirframeType::kFixedWing;
  pr.H = p_.segments;
  pr.vmax = af.max_speed();
  pr.body = af.body_radius();
  pr.max_alt = af.max_altitude();
  const double range = v.sensing_range > 0 ? v.sensing_range : 10.0 * pr.vmax;
  pr.T = std::max(0.5, p_.horizon_range_frac * range / pr.vmax);
  pr.dt = pr.T / pr.H;
  pr.p0 = v.pos;
  pr.v0 = v.vel;
  pr.goal = v.goal;
  pr.psi0 = v.rpy.z();
  if (pr.fixedwing) {
    const sim::FixedWingParams& fw = af.fixedwing;
    pr.vmin = fw.min_speed_mps;
    pr.wmax = fw.max_turn_rate_rps;
    pr.climb = fw.min_speed_mps * std::sin(fw.max_climb_angle_rad);
    pr.descent = fw.min_speed_mps * std::sin(fw.max_descent_angle_rad);
    pr.cruise = std::clamp(p_.cruise_frac * pr.vmax, pr.vmin, pr.vmax);
  } else {
    pr.vmin = 0.0;
    pr.wmax = 0.0;
    pr.climb = pr.descent = af.multirotor.max_climb_rate_mps;
    pr.cruise = p_.cruise_frac * pr.vmax;
    const double tau = std::max(p_.velocity_tau_s, 1e-6);
    pr.lag_a = std::exp(-pr.dt / tau);
    pr.lag_b = tau * (1.0 - pr.lag_a) / pr.dt;
  }

  // Formation spacing: the smallest distance between two formation offsets.
  double spacing = std::numeric_limits<double>::infinity();
  const auto& offs = v.formation_offsets;
  for (size_t j = 1; j < offs.size(); ++j) {
    for (size_t i = 0; i < j; ++i) spacing = std::min(spacing, (offs[i] - offs[j]).norm());
  }
  if (!(spacing > 1e-6) || !std::isfinite(spacing)) spacing = 10.0 * pr.body;
  pr.spacing = spacing;
  pr.d_safe = p_.safe_frac * spacing;
  pr.d_sep = p_.separation_frac * spacing;
  pr.reach = pr.cruise * pr.T;
  const Vector3d to_goal = pr.goal - pr.p0;
  const double goal_dist = to_goal.norm();
  pr.goal_in_reach = goal_dist <= pr.reach;
  Vector3d goal_dir = goal_dist > 1e-9 ? Vector3d(to_goal / goal_dist) : Vector3d::Zero();
  pr.formation_scale = p_.formation_fade > 0
                           ? std::clamp(goal_dist / (p_.formation_fade * pr.reach), 0.0, 1.0)
                           : 1.0;
  // Fixed-wing go-around: a goal deeper than go_around_frac * spacing inside one
  // of the tightest turning circles (radius v_min / w_max, left and right of the
  // heading) cannot be reached by turning; the carrots then lead straight ahead
  // until it is outside.
  pr.go_around = false;
  if (pr.fixedwing) {
    const double r = pr.vmin / pr.wmax;
    const double inside = r - p_.go_around_frac * spacing;
    const Vector3d left(-std::sin(pr.psi0), std::cos(pr.psi0), 0.0);
    const Vector3d rel(to_goal.x(), to_goal.y(), 0.0);
    pr.go_around = (rel - r * left).norm() < inside || (rel + r * left).norm() < inside;
    if (pr.go_around) {
      pr.goal_in_reach = false;
      goal_dir = Vector3d(std::cos(pr.psi0), std::sin(pr.psi0), 0.0);
    }
  }
  pr.carrot.resize(static_cast<size_t>(pr.H));
  for (int k = 1; k <= pr.H; ++k) {
    const double along =
        pr.go_around ? pr.cruise * k * pr.dt : std::min(goal_dist, pr.cruise * k * pr.dt);
    pr.carrot[static_cast<size_t>(k - 1)] = pr.p0 + along * goal_dir;
  }

  // Neighbours at the segment ends, constant velocity (data age included).
  pr.m = std::min(static_cast<int>(v.neighbours.size()), kMaxFormationPoints - 1);
  pr.nbr.resize(static_cast<size_t>(pr.H * pr.m));
  for (int j = 0; j < pr.m; ++j) {
    const sim::NeighbourInfo& nb = v.neighbours[static_cast<size_t>(j)];
    const Vector3d q0 = pr.p0 + nb.rel_pos;
    const Vector3d qv = pr.v0 + nb.rel_vel;
    for (int k = 1; k <= pr.H; ++k) {
      pr.nbr[static_cast<size_t>((k - 1) * pr.m + j)] = q0 + qv * (k * pr.dt + nb.age_s);
    }
  }

  // Desired local formation: own offset and the neighbours' offsets.
  pr.desired.clear();
  pr.desired.push_back(v.offset);
  bool ids_ok = true;
  for (int j = 0; j < pr.m; ++j) {
    const int id = v.neighbours[static_cast<size_t>(j)].id;
    if (id < 0 || static_cast<size_t>(id) >= offs.size()) {
      ids_ok = false;
      break;
    }
    pr.desired.push_back(offs[static_cast<size_t>(id)]);
  }
  pr.use_shape = ids_ok && pr.m >= 2 && p_.w_formation * pr.formation_scale > 0;
  if (pr.use_shape) pr.shape.set_desired(pr.desired, p_.sigma);
  pr.pts.resize(static_cast<size_t>(pr.m + 1));
  pr.gpts.resize(static_cast<size_t>(pr.m + 1));

  // Obstacles within reach of the horizon.
  pr.field = v.field;
  pr.obs.clear();
  pr.obs_margin.clear();
  if (v.field != nullptr) {
    const double reach = pr.vmax * pr.T + pr.d_safe + pr.body;
    for (int id : v.sensed_obstacles) {
      const double margin = v.field->obstacle(id).threat_margin;
      if (v.field->distance(id, pr.p0) - margin < reach) {
        pr.obs.push_back(id);
        pr.obs_margin.push_back(margin);
      }
    }
  }

  // Bounds of the plan variables.
  for (int k = 0; k < pr.H; ++k) {
    const size_t i = static_cast<size_t>(3 * k);
    if (pr.fixedwing) {
      lb_[i] = -pr.wmax, ub_[i] = pr.wmax;
      lb_[i + 1] = pr.vmin, ub_[i + 1] = pr.vmax;
      lb_[i + 2] = -pr.descent, ub_[i + 2] = pr.climb;
    } else {
      lb_[i] = lb_[i + 1] = -pr.vmax;
      ub_[i] = ub_[i + 1] = pr.vmax;
      lb_[i + 2] = -pr.descent, ub_[i + 2] = pr.climb;
    }
  }
}

double PicoPolicy::cost(const double* x, double* grad) {
  Problem& pr = *prob_;
  ++evaluations_;
  const int H = pr.H;
  const double dt = pr.dt;
  const auto uk = [](int k) { return static_cast<size_t>(k); };

  // Commanded velocities u_k and segment velocities w_k (multi-rotor: first-order
  // lag v' = (u - v) / tau from v_0, w_k = u_k + (v_k - u_k) b the segment mean,
  // v_{k+1} = u_k + (v_k - u_k) a with a = exp(-dt / tau), b = tau (1 - a) / dt).
  Vector3d vel = pr.v0;
  double cum = 0.0;
  for (int k = 0; k < H; ++k) {
    const double* xk = x + 3 * k;
    if (pr.fixedwing) {
      const double psi = pr.psi0 + dt * (cum + 0.5 * xk[0]);
      cum += xk[0];
      pr.psi[uk(k)] = psi;
      pr.u[uk(k)] = Vector3d(xk[1] * std::cos(psi), xk[1] * std::sin(psi), xk[2]);
      pr.w[uk(k)] = pr.u[uk(k)];
    } else {
      pr.u[uk(k)] = Vector3d(xk[0], xk[1], xk[2]);
      pr.w[uk(k)] = pr.u[uk(k)] + pr.lag_b * (vel - pr.u[uk(k)]);
      vel = pr.u[uk(k)] + pr.lag_a * (vel - pr.u[uk(k)]);
    }
  }
  // Positions at the segment ends.
  pr.p[0] = pr.p0;
  for (int k = 0; k < H; ++k) pr.p[uk(k + 1)] = pr.p[uk(k)] + dt * pr.w[uk(k)];
  for (auto& g : pr.gp) g.setZero();
  for (auto& g : pr.gu) g.setZero();
  double J = 0.0;

  // Eq. P1: formation similarity of self + neighbours at each segment end.
  if (pr.use_shape) {
    const double wf = pr.formation_scale * p_.w_formation / H;
    for (int k = 1; k <= H; ++k) {
      pr.pts[0] = pr.p[uk(k)];
      for (int j = 0; j < pr.m; ++j) pr.pts[uk(j + 1)] = pr.nbr[uk((k - 1) * pr.m + j)];
      J += wf * pr.shape.eval(pr.pts, grad ? std::span<Vector3d>(pr.gpts) : std::span<Vector3d>());
      if (grad) pr.gp[uk(k)] += wf * pr.gpts[0];
    }
  }

  // Eq. P2, P3: obstacles, ground and ceiling at the segment ends and mid-points.
  {
    const double wo = p_.w_obstacle / (2.0 * H);
    const double wt = p_.w_threat / (2.0 * H);
    const double ground = pr.body + p_.min_altitude_m;
    for (int k = 1; k <= H; ++k) {
      for (int half = 0; half < 2; ++half) {
        const Vector3d xs =
            half == 0 ? pr.p[uk(k)] : Vector3d(0.5 * (pr.p[uk(k - 1)] + pr.p[uk(k)]));
        Vector3d g = Vector3d::Zero();
        double dh;
        for (size_t o = 0; o < pr.obs.size(); ++o) {
          Vector3d closest;
          const double dist = pr.field->distance(pr.obs[o], xs, &closest);
          const double c = dist - pr.body - pr.obs_margin[o];
          if (c >= pr.d_safe) continue;
          J += wo * hinge(c, pr.d_safe, dh);
          double dc = wo * dh;
          if (c < 0.0) {
            // Inside the threat zone: a barrier that reaches 10 w_threat at contact.
            double db;
            J += wt * threat_barrier(-c / std::max(pr.obs_margin[o], pr.body), db);
            dc -= wt * db / std::max(pr.obs_margin[o], pr.body);
          }
          const Vector3d away = xs - closest;
          const double an = away.norm();
          if (an > 1e-12) g += dc * (dist >= 0 ? 1.0 : -1.0) * away / an;
        }
        const double cz = xs.z() - ground;
        if (cz < pr.d_safe) {
          J += wo * hinge(cz, pr.d_safe, dh);
          g.z() += wo * dh;
        }
        const double ctop = pr.max_alt - pr.body - xs.z();
        if (ctop < pr.d_safe) {
          J += wo * hinge(ctop, pr.d_safe, dh);
          g.z() -= wo * dh;
        }
        if (half == 0) {
          pr.gp[uk(k)] += g;
        } else {
          pr.gp[uk(k)] += 0.5 * g;
          pr.gp[uk(k - 1)] += 0.5 * g;
        }
      }
    }
  }

  // Eq. P4: separation from the predicted neighbours.
  {
    const double ws = p_.w_separation / H;
    for (int k = 1; k <= H; ++k) {
      for (int j = 0; j < pr.m; ++j) {
        const Vector3d r = pr.p[uk(k)] - pr.nbr[uk((k - 1) * pr.m + j)];
        const double rn = r.norm();
        const double c = rn - 2.0 * pr.body;
        if (c >= pr.d_sep) continue;
        double dh;
        J += ws * hinge(c, pr.d_sep, dh);
        if (rn > 1e-12) pr.gp[uk(k)] += ws * dh * r / rn;
      }
    }
  }

  // Eq. P6, progress: each segment end against the cruise carrot c_k = p_0 + min(|g - p_0|,
  // v_cruise t_k) (g - p_0) / |g - p_0| (where a UAV flying straight to its goal at
  // cruise speed would be); a fixed-wing with the goal in reach (it cannot stop)
  // is instead scored by its closest approach to the goal over the horizon.
  {
    const auto add = [&](int k, const Vector3d& target, double weight) {
      const Vector3d r = pr.p[uk(k)] - target;
      const double rn = r.norm();
      const double e = rn / pr.reach;
      const double root = std::sqrt(e * e + kProgressHuber * kProgressHuber);
      J += weight * (root - kProgressHuber);
      if (rn > 1e-12) pr.gp[uk(k)] += weight * (e / root) / pr.reach * r / rn;
    };
    if (pr.fixedwing && pr.goal_in_reach) {
      int kbest = 1;
      double dbest = std::numeric_limits<double>::infinity();
      for (int k = 1; k <= H; ++k) {
        const double d = (pr.p[uk(k)] - pr.goal).norm();
        if (d < dbest) dbest = d, kbest = k;
      }
      add(kbest, pr.goal, p_.w_progress);
    } else {
      for (int k = 1; k <= H; ++k) add(k, pr.carrot[uk(k - 1)], p_.w_progress / H);
    }
  }

  // Eq. P5, P7: smoothness (change of commanded velocity) and the speed limit.
  {
    const double wsm = p_.w_smooth / (H * pr.vmax * pr.vmax);
    for (int k = 0; k < H; ++k) {
      const Vector3d du = pr.u[uk(k)] - (k == 0 ? pr.v0 : pr.u[uk(k - 1)]);
      J += wsm * du.squaredNorm();
      pr.gu[uk(k)] += 2.0 * wsm * du;
      if (k > 0) pr.gu[uk(k - 1)] -= 2.0 * wsm * du;
    }
    if (!pr.fixedwing) {
      const double wsp = p_.w_speed / H;
      for (int k = 0; k < H; ++k) {
        const double un = pr.u[uk(k)].norm();
        const double over = un / pr.vmax - 1.0;
        if (over <= 0) continue;
        J += wsp * over * over;
        pr.gu[uk(k)] += wsp * 2.0 * over / pr.vmax * pr.u[uk(k)] / un;
      }
    }
  }
  if (!grad) return J;

  // Chain rule: positions -> segment velocities -> plan variables.
  Vector3d tail = Vector3d::Zero();     // sum of dJ/dp_j over j > k
  Vector3d gv_next = Vector3d::Zero();  // multi-rotor: dJ/dv_{k+1}
  for (int k = H - 1; k >= 0; --k) {
    tail += pr.gp[uk(k + 1)];
    const Vector3d gw = dt * tail;
    if (pr.fixedwing) {
      pr.gu[uk(k)] += gw;
    } else {
      pr.gu[uk(k)] += (1.0 - pr.lag_b) * gw + (1.0 - pr.lag_a) * gv_next;
      gv_next = pr.lag_b * gw + pr.lag_a * gv_next;
    }
  }
  if (!pr.fixedwing) {
    for (int k = 0; k < H; ++k) {
      for (int a = 0; a < 3; ++a) grad[3 * k + a] = pr.gu[uk(k)](a);
    }
    return J;
  }
  // Fixed-wing: u_k = (s cos psi_k, s sin psi_k, vz), psi_k = psi_0 + dt (sum_{l<k} w_l + w_k / 2).
  for (int k = 0; k < H; ++k) {
    const double c = std::cos(pr.psi[uk(k)]), s = std::sin(pr.psi[uk(k)]);
    const double speed = x[3 * k + 1];
    const Vector3d& g = pr.gu[uk(k)];
    grad[3 * k + 1] = g.x() * c + g.y() * s;
    grad[3 * k + 2] = g.z();
    pr.gpsi[uk(k)] = speed * (-g.x() * s + g.y() * c);
  }
  double later = 0.0;  // sum of dJ/dpsi_m over m > l
  for (int l = H - 1; l >= 0; --l) {
    grad[3 * l] = dt * (0.5 * pr.gpsi[uk(l)] + later);
    later += pr.gpsi[uk(l)];
  }
  return J;
}

double PicoPolicy::nlopt_objective(unsigned n, const double* x, double* grad, void* data) {
  auto* self = static_cast<PicoPolicy*>(data);
  const double f = self->cost(x, grad);
  if (f < self->best_f_) {
    self->best_f_ = f;
    std::copy_n(x, n, self->best_x_.begin());
  }
  return f;
}

double PicoPolicy::evaluate_plan(const sim::LocalView& view, std::span<const double> x,
                                 std::span<double> grad) {
  COADM_CHECK(static_cast<int>(x.size()) == plan_size(), "plan has the wrong size");
  COADM_CHECK(grad.empty() || grad.size() == x.size(), "gradient has the wrong size");
  prepare(view);
  return cost(x.data(), grad.empty() ? nullptr : grad.data());
}

std::span<const double> PicoPolicy::plan(int uav) const {
  if (uav < 0 || static_cast<size_t>(uav) >= memory_.size()) return {};
  const Memory& m = memory_[static_cast<size_t>(uav)];
  return m.has_plan ? std::span<const double>(m.plan) : std::span<const double>();
}

// Seed plan `which` of seed_count(): fan member i = which % seed_fan in the
// order 0, +1, -1, +2, -2, ...; the second set (which >= seed_fan) flies slow.
// Multi-rotor: constant velocity at headings goal direction + i * step (step =
// seed_fan_deg / ((seed_fan - 1) / 2)), vertical speed toward the goal altitude.
// Fixed-wing: member 0 turns toward the goal, the others at constant turn rates
// i * w_max / ((seed_fan - 1) / 2).
int PicoPolicy::seed_count() const {
  return p_.seed_fan * (p_.seed_slow_frac > 0 ? 2 : 1);
}

void PicoPolicy::seed_plan(int which, std::vector<double>& x) const {
  const Problem& pr = *prob_;
  const Vector3d to_goal = pr.goal - pr.p0;
  const double vz = std::clamp(to_goal.z() / pr.T, -pr.descent, pr.climb);
  const int member = which % p_.seed_fan;
  const bool slow = which >= p_.seed_fan;
  const int side = member == 0 ? 0 : (member % 2 == 1 ? 1 : -1);
  const double step = side * ((member + 1) / 2) / std::max(1.0, 0.5 * (p_.seed_fan - 1));
  const double goal_heading = std::atan2(to_goal.y(), to_goal.x());
  for (int k = 0; k < pr.H; ++k) {
    double* xk = x.data() + 3 * k;
    if (pr.fixedwing) {
      const double err = std::remainder(goal_heading - pr.psi0, 2.0 * M_PI);
      xk[0] = member == 0 ? std::clamp(err / (0.5 * pr.T), -pr.wmax, pr.wmax) : step * pr.wmax;
      xk[1] = slow ? pr.vmin : pr.cruise;
      xk[2] = vz;
    } else {
      const double dist = to_goal.head<2>().norm();
      const double speed = std::min(pr.cruise, dist / pr.T) * (slow ? p_.seed_slow_frac : 1.0);
      const double heading = goal_heading + step * p_.seed_fan_deg * M_PI / 180.0;
      xk[0] = dist > 1e-9 ? speed * std::cos(heading) : 0.0;
      xk[1] = dist > 1e-9 ? speed * std::sin(heading) : 0.0;
      xk[2] = vz;
    }
  }
}

// Moves a plan dt seconds forward in time (linear interpolation between
// segments, the last one held).
void PicoPolicy::shift_plan(std::vector<double>& x, double dt) const {
  const int H = p_.segments;
  const double f = std::clamp(dt / prob_->dt, 0.0, 1.0);
  for (int k = 0; k < H; ++k) {
    const int k1 = std::min(k + 1, H - 1);
    for (int a = 0; a < 3; ++a) {
      x[static_cast<size_t>(3 * k + a)] =
          (1.0 - f) * x[static_cast<size_t>(3 * k + a)] + f * x[static_cast<size_t>(3 * k1 + a)];
    }
  }
}

void PicoPolicy::command(const sim::LocalView& v, const std::vector<double>& x,
                         std::span<float> action) const {
  if (v.airframe->type == sim::AirframeType::kFixedWing) {
    // Heading command that makes action_from_velocity ask for turn rate w_0.
    const double heading = v.rpy.z() + x[0] / kFixedWingHeadingGain;
    const Vector3d vel(x[1] * std::cos(heading), x[1] * std::sin(heading), x[2]);
    sim::action_from_velocity(v, vel, 0.0, action);
    return;
  }
  Vector3d vel(x[0], x[1], x[2]);
  const double vmax = v.airframe->max_speed();
  if (vel.norm() > vmax) vel *= vmax / vel.norm();
  double yaw_rate = 0.0;
  if (vel.head<2>().norm() > 0.3) {
    const double err = std::remainder(std::atan2(vel.y(), vel.x()) - v.rpy.z(), 2.0 * M_PI);
    yaw_rate = p_.yaw_gain * err;
  }
  sim::action_from_velocity(v, vel, yaw_rate, action);
}

void PicoPolicy::act(const sim::Observation& obs, std::span<float>, std::span<float> action) {
  const sim::LocalView& v = obs.view;
  COADM_CHECK(v.uav >= 0, "view without a UAV id");
  if (static_cast<size_t>(v.uav) >= memory_.size()) {
    memory_.resize(static_cast<size_t>(v.uav) + 1);
  }
  Memory& mem = memory_[static_cast<size_t>(v.uav)];
  mem.plan.resize(static_cast<size_t>(plan_size()));
  const double decision_dt = spec_.decision_dt_s > 0 ? spec_.decision_dt_s : 0.1;

  // Between optimizations: fly the stored plan.
  if (mem.has_plan && mem.since_replan + 1 < p_.replan_every) {
    shift_plan(mem.plan, decision_dt);
    ++mem.since_replan;
    command(v, mem.plan, action);
    return;
  }

  prepare(v);
  // Start from the best of the warm start and the seed plans.
  const auto clamp_to_bounds = [&](std::vector<double>& x) {
    for (size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(x[i], lb_[i], ub_[i]);
  };
  double f0 = std::numeric_limits<double>::infinity();
  if (mem.has_plan) {
    shift_plan(mem.plan, decision_dt);
    clamp_to_bounds(mem.plan);
    f0 = cost(mem.plan.data(), nullptr);
    x_ = mem.plan;
  }
  for (int s = 0; s < seed_count(); ++s) {
    seed_plan(s, best_x_);
    clamp_to_bounds(best_x_);
    const double f = cost(best_x_.data(), nullptr);
    if (f < f0) {
      f0 = f;
      x_ = best_x_;
    }
  }
  if (!(f0 < std::numeric_limits<double>::infinity())) {
    // Every start evaluated to NaN/Inf (a broken view): fly seed 0 unoptimized.
    seed_plan(0, x_);
    clamp_to_bounds(x_);
    mem.plan = x_;
    mem.has_plan = true;
    mem.since_replan = 0;
    ++solver_failures_;
    command(v, mem.plan, action);
    return;
  }
  best_x_ = x_;
  best_f_ = f0;

  // Optimize; on an NLopt failure the best plan seen so far is kept.
  opt_->set_lower_bounds(lb_);
  opt_->set_upper_bounds(ub_);
  double f = 0.0;
  try {
    opt_->optimize(x_, f);
  } catch (const std::runtime_error&) {
    ++solver_failures_;
  }
  mem.plan = best_x_;
  mem.has_plan = true;
  mem.since_replan = 0;
  command(v, mem.plan, action);
}

std::unique_ptr<sim::Policy> make_pico(const std::string& params_file) {
  PicoParams p;
  load_params(params_file, [&](YamlMap& m) { p.read(m); });
  return std::make_unique<PicoPolicy>(p);
}

}  // namespace coadm::planners
