#include "metrics/metrics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/format.hpp"
#include "sim/formation.hpp"

namespace coadm::metrics {

using Eigen::Vector3d;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

namespace {

Vector3d vec3(const nlohmann::json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

// Two-sided 95% Student t critical values for df = 1..30.
double t95(int df) {
  static const double t[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                               2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                               2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (df < 1) return 0.0;
  if (df <= 30) return t[df - 1];
  return 1.96 + 2.4 / df;  // smooth approach to the normal value
}

}  // namespace

double menger_curvature(const Vector3d& p0, const Vector3d& p1, const Vector3d& p2) {
  const double a = (p1 - p0).norm(), b = (p2 - p1).norm(), c = (p2 - p0).norm();
  if (a < 1e-3 || b < 1e-3 || c < 1e-3) return kNaN;
  return 2.0 * (p1 - p0).cross(p2 - p0).norm() / (a * b * c);
}

void pairwise_distances(const std::vector<Vector3d>& p, std::vector<double>& out) {
  out.clear();
  for (size_t i = 0; i < p.size(); ++i) {
    for (size_t j = i + 1; j < p.size(); ++j) out.push_back((p[i] - p[j]).norm());
  }
}

double ssim(const std::vector<double>& x, const std::vector<double>& y) {
  return sim::distance_ssim(x, y);
}

EpisodeMetrics compute_episode(const sim::Trajectory& t) {
  EpisodeMetrics m;
  const auto& h = t.header;
  const auto& res = h.at("result");
  const int n = t.n_uav;
  const size_t frames = t.n_frames();
  m.n_uav = n;
  m.end = res.at("end").get<std::string>();
  m.success = res.at("success").get<bool>();
  m.uavs_done = res.at("uavs_done").get<int>();
  m.uavs_crashed = res.at("uavs_crashed").get<int>();
  m.uavs_timed_out = res.value("uavs_timed_out", 0);
  for (auto& [cause, count] : res.at("crashes").items()) m.crashes[cause] = count.get<int>();
  m.duration_s = frames ? t.time.back() : 0.0;

  // Eq. 14: the slowest UAV's completion time.
  m.completion_time_s = kNaN;
  if (m.success) {
    double ct = 0;
    for (const auto& v : res.at("done_time_s")) ct = std::max(ct, v.get<double>());
    m.completion_time_s = ct;
  }

  std::vector<Vector3d> offsets;
  for (const auto& o : h.at("formation").at("offsets")) offsets.push_back(vec3(o));

  // A UAV's recorded points run while it flies plus the frame it stopped at.
  auto flying = [&](size_t k, int i) { return t.status(k, i) == 0; };
  auto included = [&](size_t k, int i) { return k == 0 || flying(k - 1, i); };

  // Eq. 15: path length - straight line to where the path ends, and Eq. 16
  // curvature on the path
  // thinned so kept points are at least ds apart (half the distance flown at
  // max speed in one recording period): near-hover jitter then adds no
  // points, instead of centimetre scribbles with curvatures of 1/cm.
  double ds = 0.0;
  if (h.contains("airframe") && h.contains("episode")) {
    ds = 0.5 * h["airframe"].value("max_speed_mps", 0.0) * h["episode"].value("record_dt_s", 0.0);
  }
  m.swarm_curvature.assign(frames, kNaN);
  std::vector<double> sum_k(frames, 0.0);
  std::vector<int> cnt_k(frames, 0);
  double all_k = 0;
  int all_n = 0;
  std::vector<Vector3d> pts;
  std::vector<size_t> tags;
  for (int i = 0; i < n; ++i) {
    double path = 0;
    pts.assign(1, t.pos(0, i));
    tags.assign(1, 0);
    size_t last = 0;  // the path's end: the UAV's last recorded point
    for (size_t k = 1; k < frames && included(k, i); ++k) {
      last = k;
      const Vector3d b = t.pos(k, i);
      path += (b - t.pos(k - 1, i)).norm();
      // Keep a recorded point once it is at least ds from the last kept one.
      if ((b - pts.back()).norm() >= ds) {
        pts.push_back(b);
        tags.push_back(k);
      }
    }
    const double straight = (t.pos(last, i) - t.pos(0, i)).norm();
    m.path_length_m += path;
    m.extra_distance_m += path - straight;
    for (size_t q = 1; q + 1 < pts.size(); ++q) {
      const double kap = menger_curvature(pts[q - 1], pts[q], pts[q + 1]);
      if (std::isnan(kap)) continue;
      sum_k[tags[q]] += kap;
      ++cnt_k[tags[q]];
      all_k += kap;
      ++all_n;
    }
  }
  m.extra_distance_per_uav_m = m.extra_distance_m / n;
  m.curvature_mean_inv_m = all_n ? all_k / all_n : kNaN;
  double kmin = std::numeric_limits<double>::infinity(), kmax = -kmin;
  for (size_t k = 0; k < frames; ++k) {
    if (cnt_k[k] == 0) continue;
    m.swarm_curvature[k] = sum_k[k] / cnt_k[k];
    kmin = std::min(kmin, m.swarm_curvature[k]);
    kmax = std::max(kmax, m.swarm_curvature[k]);
  }
  // Eq. 17: normalized to [-1, 1] by the run's min and max.
  m.swarm_curvature_normalized.assign(frames, kNaN);
  double nsum = 0;
  int ncount = 0;
  for (size_t k = 0; k < frames; ++k) {
    if (std::isnan(m.swarm_curvature[k])) continue;
    // A series constant up to rounding normalizes to 0, not to amplified noise.
    const bool flat = kmax - kmin <= 1e-9 * std::max(1e-12, std::abs(kmax));
    const double v = flat ? 0.0 : 2.0 * (m.swarm_curvature[k] - kmin) / (kmax - kmin) - 1.0;
    m.swarm_curvature_normalized[k] = v;
    nsum += v;
    ++ncount;
  }
  m.curvature_normalized_mean = ncount ? nsum / ncount : kNaN;

  // Eq. 18 and formation RMSE over the frames where every UAV flies; minimum
  // separation over pairs of flying UAVs.
  std::vector<double> ref, cur;
  pairwise_distances(offsets, ref);
  std::vector<Vector3d> p(static_cast<size_t>(n));
  double ssim_sum = 0, err2 = 0, min_sep = std::numeric_limits<double>::infinity();
  double edge_err = kNaN;
  for (size_t k = 0; k < frames; ++k) {
    bool all = true;
    for (int i = 0; i < n; ++i) {
      p[static_cast<size_t>(i)] = t.pos(k, i);
      all &= flying(k, i);
      if (!flying(k, i)) continue;
      for (int j = 0; j < i; ++j) {
        if (flying(k, j)) min_sep = std::min(min_sep, (t.pos(k, i) - t.pos(k, j)).norm());
      }
    }
    if (!all || n < 2) continue;
    pairwise_distances(p, cur);
    ssim_sum += ssim(cur, ref);
    if (t.time[k] >= kStrictSettleS) {
      double e = std::isnan(edge_err) ? 0.0 : edge_err;
      for (size_t q = 0; q < cur.size(); ++q) {
        if (ref[q] > 1e-9) e = std::max(e, std::abs(cur[q] - ref[q]) / ref[q]);
      }
      edge_err = e;
    }
    Vector3d centre = Vector3d::Zero();
    for (int i = 0; i < n; ++i) centre += p[static_cast<size_t>(i)] - offsets[static_cast<size_t>(i)];
    centre /= n;
    for (int i = 0; i < n; ++i) {
      err2 += (p[static_cast<size_t>(i)] - centre - offsets[static_cast<size_t>(i)]).squaredNorm();
    }
    ++m.formation_frames;
  }
  m.ssim = m.formation_frames ? ssim_sum / m.formation_frames : kNaN;
  m.vssim = 1.0 - m.ssim;
  m.formation_rmse_m = m.formation_frames ? std::sqrt(err2 / (m.formation_frames * n)) : kNaN;
  m.min_separation_m = min_sep;
  m.max_edge_error = edge_err;
  return m;
}

bool strict_success(const EpisodeMetrics& m) {
  return m.success && m.uavs_crashed == 0 && std::isfinite(m.max_edge_error) &&
         m.max_edge_error < kStrictEdgeError;
}

Paired paired(const std::map<ScenarioKey, double>& a, const std::map<ScenarioKey, double>& b) {
  Paired r;
  std::vector<double> va, vb, d;
  for (const auto& [key, x] : a) {
    const auto it = b.find(key);
    if (it == b.end() || !std::isfinite(x) || !std::isfinite(it->second)) continue;
    va.push_back(x);
    vb.push_back(it->second);
    d.push_back(x - it->second);
  }
  r.pairs = static_cast<int>(d.size());
  r.mean_a = mean_ci(va).mean;
  r.mean_b = mean_ci(vb).mean;
  r.diff = mean_ci(d);
  return r;
}

MeanCi mean_ci(const std::vector<double>& values) {
  MeanCi r;
  double s = 0;
  for (double v : values) {
    if (std::isnan(v) || std::isinf(v)) continue;
    s += v;
    ++r.n;
  }
  if (r.n == 0) {
    r.mean = kNaN;
    return r;
  }
  r.mean = s / r.n;
  if (r.n < 2) return r;
  double ss = 0;
  for (double v : values) {
    if (std::isnan(v) || std::isinf(v)) continue;
    ss += (v - r.mean) * (v - r.mean);
  }
  r.ci95 = t95(r.n - 1) * std::sqrt(ss / (r.n - 1) / r.n);
  return r;
}

const std::vector<MetricField>& metric_fields() {
  using E = EpisodeMetrics;
  using A = AggregateMetrics;
  static const std::vector<MetricField> f = {
      {"duration_s", &E::duration_s, nullptr, false, nullptr, "s", 1},
      {"completion_time_s", &E::completion_time_s, &A::completion_time_s, true,
       "Task completion time CT (Eq. 14)", "s", 1},
      {"extra_distance_m", &E::extra_distance_m, &A::extra_distance_m, true,
       "Extra flight distance, swarm sum (Eq. 15)", "m", 1},
      {"extra_distance_per_uav_m", &E::extra_distance_per_uav_m, &A::extra_distance_per_uav_m, true,
       "Extra flight distance per UAV (Eq. 15)", "m", 2},
      {"path_length_m", &E::path_length_m, nullptr, false, nullptr, "m", 1},
      {"curvature_mean_inv_m", &E::curvature_mean_inv_m, &A::curvature_mean_inv_m, true,
       "Mean trajectory curvature (Eq. 16)", "1/m", 4},
      {"curvature_normalized_mean", &E::curvature_normalized_mean, &A::curvature_normalized_mean, true,
       "Normalized curvature (Eq. 17)", "", 3},
      {"vssim", &E::vssim, &A::vssim, true, "Formation dissimilarity VSSIM = 1 - SSIM (Eq. 18)", "", 4},
      {"ssim", &E::ssim, &A::ssim, true, "Formation SSIM", "", 4},
      {"min_separation_m", &E::min_separation_m, &A::min_separation_m, false, "Minimum separation", "m", 2},
      {"formation_rmse_m", &E::formation_rmse_m, &A::formation_rmse_m, true, "Formation RMSE to the slots",
       "m", 2},
      {"max_edge_error", &E::max_edge_error, &A::max_edge_error, true,
       "Largest relative edge-length error after the start (strict success below 0.10)", "", 3},
  };
  return f;
}

AggregateMetrics aggregate(const std::vector<EpisodeMetrics>& eps) {
  AggregateMetrics a;
  a.episodes = static_cast<int>(eps.size());
  int crash_eps = 0, uavs = 0;
  std::map<std::string, int> crashed;
  for (const auto& e : eps) {
    a.successes += e.success;
    a.strict_successes += strict_success(e);
    crash_eps += e.uavs_crashed > 0;
    uavs += e.n_uav;
    for (const auto& [cause, c] : e.crashes) crashed[cause] += c;
    crashed["timeout"] += e.uavs_timed_out;
  }
  if (a.episodes > 0) {
    a.success_rate = static_cast<double>(a.successes) / a.episodes;
    a.strict_success_rate = static_cast<double>(a.strict_successes) / a.episodes;
    a.crash_episode_rate = static_cast<double>(crash_eps) / a.episodes;
    for (const auto& [cause, c] : crashed) a.crash_rate[cause] = static_cast<double>(c) / uavs;
  }
  std::vector<double> v;
  for (const MetricField& f : metric_fields()) {
    if (!f.mean) continue;
    v.clear();
    for (const auto& e : eps) {
      if (!f.successful_only || e.success) v.push_back(e.*f.value);
    }
    a.*f.mean = mean_ci(v);
  }
  return a;
}

std::string to_text(const MeanCi& m, int precision) {
  if (m.n == 0) return "-";
  return fixed_number(m.mean, precision) + " +- " + fixed_number(m.ci95, precision);
}

std::string summary_text(const AggregateMetrics& a) {
  std::string s = fmt::format("{} episode(s): success {:.0f}% ({}), strict success {:.0f}% ({}), episodes with a "
                              "crash {:.0f}%\n",
                              a.episodes, 100 * a.success_rate, a.successes, 100 * a.strict_success_rate,
                              a.strict_successes, 100 * a.crash_episode_rate);
  for (const bool successful : {true, false}) {
    s += successful ? fmt::format("over the {} successful episode(s):\n", a.successes)
                    : std::string("over all episodes:\n");
    for (const MetricField& f : metric_fields()) {
      if (!f.mean || !f.title || f.successful_only != successful) continue;
      const MeanCi& m = a.*f.mean;
      s += fmt::format("  {}: {}{}{}\n", f.title, to_text(m, f.precision),
                       f.unit[0] && m.n ? std::string(" ") + f.unit : "", m.n ? fmt::format("  (n={})", m.n) : "");
    }
  }
  return s;
}

namespace {
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json to_json(const MeanCi& m) { return {{"mean", num(m.mean)}, {"ci95", num(m.ci95)}, {"n", m.n}}; }

nlohmann::json to_json(const EpisodeMetrics& m, bool with_series) {
  nlohmann::json j = {{"end", m.end},
                      {"success", m.success},
                      {"n_uav", m.n_uav},
                      {"uavs_done", m.uavs_done},
                      {"uavs_crashed", m.uavs_crashed},
                      {"uavs_timed_out", m.uavs_timed_out},
                      {"strict_success", strict_success(m)},
                      {"crashes", m.crashes},
                      {"formation_frames", m.formation_frames}};
  for (const MetricField& f : metric_fields()) j[f.key] = num(m.*f.value);
  if (with_series) {
    nlohmann::json k = nlohmann::json::array(), kn = nlohmann::json::array();
    for (double v : m.swarm_curvature) k.push_back(num(v));
    for (double v : m.swarm_curvature_normalized) kn.push_back(num(v));
    j["swarm_curvature"] = k;
    j["swarm_curvature_normalized"] = kn;
  }
  return j;
}

nlohmann::json to_json(const AggregateMetrics& a) {
  nlohmann::json j = {{"episodes", a.episodes},
                      {"successes", a.successes},
                      {"success_rate", a.success_rate},
                      {"strict_successes", a.strict_successes},
                      {"strict_success_rate", a.strict_success_rate},
                      {"crash_episode_rate", a.crash_episode_rate},
                      {"crash_rate", a.crash_rate}};
  for (const MetricField& f : metric_fields()) {
    if (f.mean) j[f.key] = to_json(a.*f.mean);
  }
  return j;
}

}  // namespace coadm::metrics
