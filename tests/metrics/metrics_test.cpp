#include "metrics/metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

namespace coadm::metrics {

using Eigen::Vector3d;

namespace {

// A hand-made trajectory: positions(frame, uav) from a function, offsets,
// goals; status flying until done_frame[i] (then done) or crashed.
struct Builder {
  int n = 7;
  int frames = 101;
  double dt = 0.1;
  std::vector<Vector3d> offsets, goals;
  std::function<Vector3d(int, int)> pos;
  std::vector<int> stop_frame;     // frame at which UAV i stops flying (-1 never)
  std::vector<int> stop_status;    // 1 done, 2 crashed
  std::string end = "success";

  sim::Trajectory build() const {
    sim::Trajectory t;
    t.n_uav = n;
    nlohmann::json res;
    nlohmann::json done_times = nlohmann::json::array(), crashes = {{"obstacle", 0}, {"uav", 0}};
    int done = 0, crashed = 0;
    for (int i = 0; i < n; ++i) {
      const int sf = stop_frame.empty() ? -1 : stop_frame[i];
      const int ss = stop_status.empty() ? 1 : stop_status[i];
      done_times.push_back(sf >= 0 ? sf * dt : 0.0);
      done += sf >= 0 && ss == 1;
      crashed += sf >= 0 && ss == 2;
    }
    crashes["obstacle"] = crashed;
    res["end"] = end;
    res["success"] = end == "success";
    res["uavs_done"] = done;
    res["uavs_crashed"] = crashed;
    res["uavs_timed_out"] = 0;
    res["crashes"] = crashes;
    res["done_time_s"] = done_times;
    t.header["result"] = res;
    nlohmann::json g = nlohmann::json::array(), o = nlohmann::json::array();
    for (const auto& v : goals) g.push_back({v.x(), v.y(), v.z()});
    for (const auto& v : offsets) o.push_back({v.x(), v.y(), v.z()});
    t.header["goals"] = g;
    t.header["formation"]["offsets"] = o;
    for (int k = 0; k < frames; ++k) {
      t.time.push_back(k * dt);
      for (int i = 0; i < n; ++i) {
        const int sf = stop_frame.empty() ? -1 : stop_frame[i];
        const int kk = sf >= 0 ? std::min(k, sf) : k;
        const Vector3d p = pos(kk, i);
        double row[sim::kTrajUavFields] = {p.x(), p.y(), p.z()};
        row[16] = (sf >= 0 && k >= sf) ? (stop_status.empty() ? 1 : stop_status[i]) : 0;
        t.data.insert(t.data.end(), row, row + sim::kTrajUavFields);
      }
    }
    return t;
  }
};

std::vector<Vector3d> hexagon(double d) {
  std::vector<Vector3d> s = {Vector3d::Zero()};
  for (int k = 0; k < 6; ++k) s.emplace_back(d * std::cos(k * M_PI / 3), d * std::sin(k * M_PI / 3), 0);
  return s;
}

Builder straight_flight() {
  Builder b;
  b.offsets = hexagon(3.0);
  for (const auto& o : b.offsets) b.goals.push_back(o + Vector3d(10, 0, 10));
  b.pos = [o = b.offsets](int k, int i) -> Vector3d { return o[i] + Vector3d(0.1 * k, 0, 10); };
  b.stop_frame.assign(7, 100);  // at x = 10: exactly the goal
  b.stop_status.assign(7, 1);
  return b;
}

}  // namespace

TEST(Metrics, StraightFlightHasNoExtraDistanceNoCurvaturePerfectFormation) {
  const EpisodeMetrics m = compute_episode(straight_flight().build());
  EXPECT_TRUE(m.success);
  EXPECT_NEAR(m.extra_distance_m, 0.0, 1e-9);
  EXPECT_NEAR(m.extra_distance_per_uav_m, 0.0, 1e-9);
  EXPECT_NEAR(m.path_length_m, 70.0, 1e-9);
  EXPECT_NEAR(m.curvature_mean_inv_m, 0.0, 1e-12);
  EXPECT_NEAR(m.ssim, 1.0, 1e-12);
  EXPECT_NEAR(m.vssim, 0.0, 1e-12);
  EXPECT_NEAR(m.formation_rmse_m, 0.0, 1e-12);
  EXPECT_NEAR(m.min_separation_m, 3.0, 1e-9);
  EXPECT_NEAR(m.completion_time_s, 10.0, 1e-12);
}

TEST(Metrics, CircleOfRadiusRHasCurvatureOneOverR) {
  for (double r : {2.0, 5.0, 20.0}) {
    Builder b = straight_flight();
    b.pos = [r, o = b.offsets](int k, int i) -> Vector3d {
      const double a = 0.02 * k;
      return o[i] + Vector3d(r * std::cos(a), r * std::sin(a), 10);
    };
    b.stop_frame.clear();
    b.end = "timeout";
    const EpisodeMetrics m = compute_episode(b.build());
    EXPECT_NEAR(m.curvature_mean_inv_m, 1.0 / r, 1e-9 / r) << r;
    for (size_t k = 1; k + 1 < m.swarm_curvature.size(); ++k) EXPECT_NEAR(m.swarm_curvature[k], 1.0 / r, 1e-9);
    // A constant series normalizes to 0 (Eq. 17 with max = min).
    EXPECT_NEAR(m.curvature_normalized_mean, 0.0, 1e-9);
  }
}

TEST(Metrics, NormalizedCurvatureSpansMinusOneToOne) {
  Builder b = straight_flight();
  // Straight for 50 frames, then a circle of radius 4: series 0 ... 0.25.
  b.pos = [o = b.offsets](int k, int i) -> Vector3d {
    if (k <= 50) return Vector3d(o[i] + Vector3d(0.1 * k, 0, 10));
    const double a = 0.1 * (k - 50) / 4.0;
    return Vector3d(o[i] + Vector3d(5 + 4 * std::sin(a), 4 - 4 * std::cos(a), 10));
  };
  b.stop_frame.clear();
  b.end = "timeout";
  const EpisodeMetrics m = compute_episode(b.build());
  double lo = 1e9, hi = -1e9;
  for (double v : m.swarm_curvature_normalized) {
    if (std::isnan(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_DOUBLE_EQ(lo, -1.0);
  EXPECT_DOUBLE_EQ(hi, 1.0);
}

TEST(Metrics, ScaledOrShuffledFormationHasLowerSimilarity) {
  const auto ref = hexagon(3.0);
  std::vector<double> y, x;
  pairwise_distances(ref, y);
  EXPECT_DOUBLE_EQ(ssim(y, y), 1.0);
  auto scaled = ref;
  for (auto& p : scaled) p *= 1.5;
  pairwise_distances(scaled, x);
  const double s_scaled = ssim(x, y);
  EXPECT_LT(s_scaled, 1.0);
  auto shuffled = ref;
  shuffled[0] = ref[0] + Vector3d(2.5, 0, 0);  // centre UAV pushed out toward slot 1
  pairwise_distances(shuffled, x);
  EXPECT_LT(ssim(x, y), 0.99);
  // In an episode: flying a 1.5x scaled formation gives VSSIM = 1 - s_scaled.
  Builder b = straight_flight();
  b.pos = [o = b.offsets](int k, int i) -> Vector3d { return Vector3d(1.5 * o[i] + Vector3d(0.1 * k, 0, 10)); };
  const EpisodeMetrics m = compute_episode(b.build());
  EXPECT_NEAR(m.vssim, 1.0 - s_scaled, 1e-12);
  EXPECT_GT(m.formation_rmse_m, 0.5);
}

TEST(Metrics, CompletionTimeIsTheSlowestUav) {
  Builder b = straight_flight();
  b.stop_frame = {100, 90, 95, 100, 80, 100, 100};
  // UAVs that stop early still get there: each moves faster.
  b.pos = [o = b.offsets, sf = b.stop_frame](int k, int i) -> Vector3d {
    return Vector3d(o[i] + Vector3d(10.0 * std::min(1.0, k / static_cast<double>(sf[i])), 0, 10));
  };
  b.stop_frame[3] = 100;
  const EpisodeMetrics m = compute_episode(b.build());
  EXPECT_NEAR(m.completion_time_s, 10.0, 1e-12);
  b.stop_frame = {60, 70, 65, 70, 73, 50, 40};
  EXPECT_NEAR(compute_episode(b.build()).completion_time_s, 7.3, 1e-12);
}

TEST(Metrics, CrashedEpisodesCountAsTheFormulasSay) {
  Builder ok = straight_flight();
  Builder bad = straight_flight();
  bad.end = "stopped";
  bad.stop_frame = {100, 100, 30, 100, 100, 100, 100};
  bad.stop_status = {1, 1, 2, 1, 1, 1, 1};
  const EpisodeMetrics good = compute_episode(ok.build());
  const EpisodeMetrics crashed = compute_episode(bad.build());
  EXPECT_FALSE(crashed.success);
  EXPECT_TRUE(std::isnan(crashed.completion_time_s));
  EXPECT_EQ(crashed.uavs_crashed, 1);
  // The crashed UAV's path is truncated, and so is its straight line: a
  // straight flight, even cut short, has no extra distance.
  EXPECT_NEAR(crashed.extra_distance_m, 0.0, 1e-9);
  EXPECT_FALSE(strict_success(crashed));
  // SSIM only over frames where all fly: the first 30.
  EXPECT_EQ(crashed.formation_frames, 30);
  const AggregateMetrics a = aggregate({good, crashed, good});
  EXPECT_EQ(a.episodes, 3);
  EXPECT_NEAR(a.success_rate, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(a.crash_episode_rate, 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(a.crash_rate.at("obstacle"), 1.0 / 21.0, 1e-12);
  // CT and extra distance average the successful episodes only.
  EXPECT_EQ(a.completion_time_s.n, 2);
  EXPECT_NEAR(a.completion_time_s.mean, 10.0, 1e-12);
  EXPECT_EQ(a.extra_distance_m.n, 2);
  EXPECT_NEAR(a.extra_distance_m.mean, 0.0, 1e-9);
  // So does every metric of flying the task well (the one aggregation of
  // coadm eval, coadm metrics and the trainer); separation counts them all.
  EXPECT_EQ(a.vssim.n, 2);
  EXPECT_EQ(a.max_edge_error.n, 2);
  EXPECT_EQ(a.min_separation_m.n, 3);
}

TEST(Metrics, ExtraDistanceRunsToWhereThePathEnds) {
  // Stopping within the goal radius, short of the slot's centre: a straight
  // flight is still 0 (a line to the centre made it -0.5 m per UAV).
  Builder b = straight_flight();
  b.pos = [o = b.offsets](int k, int i) -> Vector3d { return o[i] + Vector3d(0.095 * k, 0, 10); };
  EXPECT_NEAR(compute_episode(b.build()).extra_distance_m, 0.0, 1e-9);
  // A right-angle dog-leg: 5 m along x, then 5 m along y (20 frames of 0.5 m
  // out of 100): 10 m flown against a sqrt(50) m straight line, per UAV.
  b.pos = [o = b.offsets](int k, int i) -> Vector3d {
    const double s = std::min(k, 100) * 0.1;
    return o[i] + (s <= 5 ? Vector3d(s, 0, 10) : Vector3d(5, s - 5, 10));
  };
  const EpisodeMetrics m = compute_episode(b.build());
  EXPECT_NEAR(m.extra_distance_per_uav_m, 10.0 - std::sqrt(50.0), 1e-9);
  EXPECT_NEAR(m.extra_distance_m, 7 * (10.0 - std::sqrt(50.0)), 1e-9);
}

TEST(Metrics, StrictSuccessNeedsTheFormationsEdgesWithinTenPercent) {
  const EpisodeMetrics exact = compute_episode(straight_flight().build());
  EXPECT_NEAR(exact.max_edge_error, 0.0, 1e-12);
  EXPECT_TRUE(strict_success(exact));
  // A formation scaled by f has every edge off by |f - 1|.
  auto scaled = [](double f, double until_s) {
    Builder b = straight_flight();
    b.pos = [o = b.offsets, f, until_s, dt = b.dt](int k, int i) -> Vector3d {
      const double g = k * dt < until_s ? f : 1.0;
      return g * o[i] + Vector3d(0.1 * k, 0, 10);
    };
    return compute_episode(b.build());
  };
  const EpisodeMetrics near = scaled(1.05, 1e9), off = scaled(1.11, 1e9), far = scaled(1.5, 1e9);
  EXPECT_NEAR(near.max_edge_error, 0.05, 1e-9);
  EXPECT_TRUE(strict_success(near));
  EXPECT_NEAR(off.max_edge_error, 0.11, 1e-9);
  EXPECT_FALSE(strict_success(off));
  EXPECT_NEAR(far.max_edge_error, 0.5, 1e-9);
  EXPECT_FALSE(strict_success(far));
  EXPECT_TRUE(far.success);  // plain success does not look at the formation
  // The start does not count: off by half for the first 1.5 s, exact after.
  const EpisodeMetrics settled = scaled(1.5, kStrictSettleS - 0.5);
  EXPECT_NEAR(settled.max_edge_error, 0.0, 1e-12);
  EXPECT_TRUE(strict_success(settled));
  // ... but the flight after it does: off only from 3 s to the end.
  Builder late = straight_flight();
  late.pos = [o = late.offsets](int k, int i) -> Vector3d {
    return (k >= 30 ? 1.2 : 1.0) * o[i] + Vector3d(0.1 * k, 0, 10);
  };
  EXPECT_FALSE(strict_success(compute_episode(late.build())));
  const AggregateMetrics a = aggregate({exact, near, off, far});
  EXPECT_EQ(a.successes, 4);
  EXPECT_EQ(a.strict_successes, 2);
  EXPECT_DOUBLE_EQ(a.strict_success_rate, 0.5);
}

TEST(Metrics, PairedComparesTheScenariosBothComplete) {
  // (obstacles, seed) -> value; the pairs are (10, 1) and (10, 2).
  const std::map<ScenarioKey, double> a = {{{10, 1}, 1.0}, {{10, 2}, 2.0}, {{20, 3}, 5.0}, {{20, 5}, std::nan("")}};
  const std::map<ScenarioKey, double> b = {{{10, 1}, 0.5}, {{10, 2}, 1.0}, {{10, 4}, 9.0}, {{20, 5}, 1.0}};
  const Paired p = paired(a, b);
  EXPECT_EQ(p.pairs, 2);
  EXPECT_DOUBLE_EQ(p.mean_a, 1.5);
  EXPECT_DOUBLE_EQ(p.mean_b, 0.75);
  EXPECT_DOUBLE_EQ(p.diff.mean, 0.75);
  // differences 0.5 and 1.0: s = sqrt(0.125), t(1) = 12.706.
  EXPECT_NEAR(p.diff.ci95, 12.706 * std::sqrt(0.125) / std::sqrt(2.0), 1e-9);
  // The pooled means over different episodes (1.0+2.0+5.0)/3 and (0.5+1+9+1)/4
  // are not what it compares.
  EXPECT_EQ(paired(a, {}).pairs, 0);
  EXPECT_TRUE(std::isnan(paired(a, {}).diff.mean));
}

TEST(Metrics, MeanAndConfidenceInterval) {
  const MeanCi m = mean_ci({1.0, 2.0, 3.0, 4.0, std::nan("")});
  EXPECT_EQ(m.n, 4);
  EXPECT_DOUBLE_EQ(m.mean, 2.5);
  // s = sqrt(5/3), t(3) = 3.182: 3.182 * s / 2.
  EXPECT_NEAR(m.ci95, 3.182 * std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
  EXPECT_EQ(mean_ci({7.0}).ci95, 0.0);
  EXPECT_TRUE(std::isnan(mean_ci({}).mean));
}

TEST(Metrics, RealRecordedEpisode) {
  // A real flight through the simulator: metrics are finite and plausible.
  sim::WorldConfig c = sim::default_world_config(sim::AirframeType::kMultirotor, sim::ScenarioType::kOpen);
  c.scenario.length_m = 30;
  sim::World w(c, 1);
  sim::TrajectoryRecorder rec;
  w.set_observer(&rec);
  w.reset(1);
  std::vector<float> a(28, 0.0f);
  for (int i = 0; i < 7; ++i) a[4 * i] = 0.7f;  // straight ahead at 70% speed
  while (!w.episode_over()) w.step(a);
  const EpisodeMetrics m = compute_episode(rec.trajectory(w));
  EXPECT_GT(m.ssim, 0.99);  // flying straight keeps the hexagon
  EXPECT_GE(m.path_length_m, 7 * 25.0);
  EXPECT_NEAR(m.min_separation_m, 3.0, 0.05);
}

}  // namespace coadm::metrics

namespace coadm::metrics {

TEST(Metrics, CurvatureIsResampledByArcLengthSoHoverJitterDoesNotCount) {
  // A circle of radius 5 flown at 1 m/s, then hovering with 1 cm jitter.
  Builder b = straight_flight();
  b.frames = 400;
  b.stop_frame.clear();
  b.end = "timeout";
  b.pos = [o = b.offsets](int k, int i) -> Vector3d {
    if (k < 200) {
      const double a = 0.02 * k;  // 0.1 m per frame on r = 5
      return o[i] + Vector3d(5 * std::sin(a), 5 - 5 * std::cos(a), 10);
    }
    const double a = 0.02 * 199;
    const Vector3d end(5 * std::sin(a), 5 - 5 * std::cos(a), 10);
    return o[i] + end + 0.01 * Vector3d(std::sin(1.7 * k), std::cos(2.3 * k), 0);
  };
  sim::Trajectory t = b.build();
  // Without timing in the header every recorded point counts: the jitter dominates.
  const double raw = compute_episode(t).curvature_mean_inv_m;
  EXPECT_GT(raw, 2.0);
  // With airframe and recording period (ds = 0.5 * 4.17 * 0.1 = 0.21 m) it does not.
  t.header["airframe"]["max_speed_mps"] = 15.0 / 3.6;
  t.header["episode"]["record_dt_s"] = 0.1;
  const EpisodeMetrics m = compute_episode(t);
  EXPECT_NEAR(m.curvature_mean_inv_m, 0.2, 0.2 * 0.02);
}

}  // namespace coadm::metrics
