#include "planners/appatt.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"
#include "planner_test_util.hpp"

namespace coadm::planners {

namespace {

namespace fs = std::filesystem;
using sim::AirframeType;

double cross2(const Vector2d& u, const Vector2d& w) {
  return u.x() * w.y() - u.y() * w.x();
}

double polyline_length(const std::vector<Vector2d>& p) {
  double len = 0.0;
  for (size_t i = 0; i + 1 < p.size(); ++i) len += (p[i + 1] - p[i]).norm();
  return len;
}

// Distance from q to the polyline p.
double distance_to_polyline(const std::vector<Vector2d>& p, const Vector2d& q) {
  double best = 1e18;
  for (size_t i = 0; i + 1 < p.size(); ++i) {
    const Vector2d ab = p[i + 1] - p[i];
    const double t = std::clamp((q - p[i]).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (p[i] + t * ab - q).norm());
  }
  return best;
}

bool path_free(const std::vector<Vector2d>& p, const std::vector<Ellipse>& ellipses) {
  for (size_t i = 0; i + 1 < p.size(); ++i) {
    for (const Ellipse& e : ellipses) {
      if (segment_hits_ellipse(e, p[i], p[i + 1])) return false;
    }
  }
  return true;
}

std::string write_tmp(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / "coadm_appatt_test";
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p.string();
}

std::string params_error(const std::string& text) {
  try {
    make_appatt(write_tmp("bad.yaml", text));
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

std::unique_ptr<sim::Policy> repository_policy() {
  return make_appatt(COADM_SOURCE_DIR "/configs/planners/appatt.yaml");
}

class AppattFlight : public ::testing::TestWithParam<AirframeType> {};

std::string airframe_name(const ::testing::TestParamInfo<AirframeType>& info) {
  return info.param == AirframeType::kMultirotor ? "Multirotor" : "FixedWing";
}

}  // namespace

// ---- Flights -------------------------------------------------------------------

TEST_P(AppattFlight, OpenWorldAllReachGoal) {
  auto policy = repository_policy();
  const auto c = testing::open_world(GetParam());
  const testing::Outcome o = testing::fly(c, *policy);
  testing::expect_all_reach_goal(o, "open world");
  // Straight paths need no replans beyond the schedule: about one per period.
  const auto& appatt = dynamic_cast<const AppattPolicy&>(*policy);
  EXPECT_LE(appatt.replans(), o.stats.uav_decisions / appatt.params().replan_period + 7 * 2);
}

TEST_P(AppattFlight, SingleObstacleAllReachGoal) {
  auto policy = repository_policy();
  const auto c = testing::single_obstacle_world(GetParam());
  const testing::Outcome o = testing::fly(c, *policy);
  testing::expect_all_reach_goal(o, "single obstacle");
  // The ellipses include the threat margin: the UAVs stay out of the threat zone.
  EXPECT_GT(o.min_obstacle_clearance, c.scenario.threat_margin_m);
}

INSTANTIATE_TEST_SUITE_P(Airframes, AppattFlight,
                         ::testing::Values(AirframeType::kMultirotor, AirframeType::kFixedWing),
                         airframe_name);

TEST(Appatt, ReplanPeriodOneReplansEveryDecision) {
  AppattParams p;
  p.replan_period = 1;
  AppattPolicy policy(p);
  const testing::Outcome o = testing::fly(testing::open_world(AirframeType::kMultirotor), policy);
  EXPECT_EQ(o.end, sim::EpisodeEnd::kSuccess);
  EXPECT_EQ(policy.replans(), o.stats.uav_decisions);
}

// ---- Geometry ------------------------------------------------------------------

TEST(Appatt, TangentPointsToCircleAreOnItAndPerpendicularToTheRadius) {
  const Ellipse c = Ellipse::circle({1.0, 2.0}, 1.5);
  const Vector2d p(6.0, -1.0);
  Vector2d left, right;
  ASSERT_TRUE(ellipse_tangent_points(c, p, left, right));
  for (const Vector2d& t : {left, right}) {
    EXPECT_NEAR((t - c.center).norm(), 1.5, 1e-9);
    EXPECT_NEAR((t - c.center).dot(t - p), 0.0, 1e-9);
  }
  // Tangent length sqrt(d^2 - r^2), one point on each side of p -> centre.
  const double tangent_len = std::sqrt((p - c.center).squaredNorm() - 1.5 * 1.5);
  EXPECT_NEAR((left - p).norm(), tangent_len, 1e-9);
  EXPECT_GT(cross2(c.center - p, left - p), 0.0);
  EXPECT_LT(cross2(c.center - p, right - p), 0.0);
  // No tangent from inside or from the boundary.
  EXPECT_FALSE(ellipse_tangent_points(c, Vector2d(1.5, 2.2), left, right));
  EXPECT_FALSE(ellipse_tangent_points(c, Vector2d(2.5, 2.0), left, right));
}

TEST(Appatt, TangentPointsToRotatedEllipseSatisfyTheTangentCondition) {
  const Ellipse e = Ellipse::make({0.5, -1.0}, 3.0, 1.2, 0.7);
  const Vector2d p(5.0, 3.0);
  Vector2d left, right;
  ASSERT_TRUE(ellipse_tangent_points(e, p, left, right));
  EXPECT_GT((left - right).norm(), 0.5);
  for (const Vector2d& t : {left, right}) {
    EXPECT_NEAR(e.level(t), 1.0, 1e-9);
    // The normal at the tangent point is perpendicular to the line from p.
    EXPECT_NEAR(e.gradient(t).normalized().dot((t - p).normalized()), 0.0, 1e-9);
    // The tangent line only touches: points just beside t along it are outside.
    const Vector2d dir = (t - p).normalized();
    EXPECT_GT(e.level(t + 1e-3 * dir), 1.0);
    EXPECT_GT(e.level(t - 1e-3 * dir), 1.0);
  }
}

TEST(Appatt, SegmentEllipseEntry) {
  const Ellipse e = Ellipse::make({0.0, 0.0}, 2.0, 1.0, 0.5 * M_PI);  // a along world y
  // Along x through the centre: enters at x = -1 (the short semi-axis).
  EXPECT_NEAR(segment_ellipse_entry(e, {-3.0, 0.0}, {3.0, 0.0}), 2.0 / 6.0, 1e-12);
  // Along y, 1.5 m off the centre line in x: misses; 0.5 m off: hits.
  EXPECT_FALSE(segment_hits_ellipse(e, {1.5, -5.0}, {1.5, 5.0}));
  EXPECT_TRUE(segment_hits_ellipse(e, {0.5, -5.0}, {0.5, 5.0}));
  // Ends before the ellipse; starts inside.
  EXPECT_FALSE(segment_hits_ellipse(e, {-3.0, 0.0}, {-1.2, 0.0}));
  EXPECT_EQ(segment_ellipse_entry(e, {0.0, 0.5}, {3.0, 0.5}), 0.0);
}

TEST(Appatt, TangentPathAroundACircleOnTheLine) {
  const Vector2d start(0.0, 0.0), goal(20.0, 0.0);
  const double r = 2.0;
  const std::vector<Ellipse> circle{Ellipse::circle({10.0, 0.0}, r)};
  std::vector<Vector2d> path;
  EXPECT_TRUE(plan_tangent_path(start, goal, circle, {}, path));
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.front(), start);
  EXPECT_EQ(path.back(), goal);
  EXPECT_TRUE(path_free(path, circle));
  const double len = polyline_length(path);
  EXPECT_GT(len, (goal - start).norm());
  EXPECT_LT(len, 2.0 * (10.0 - r) + M_PI * r);  // the half-circle detour
  // Free line: start and goal only.
  EXPECT_EQ(plan_tangent_path(start, {20.0, 5.0}, circle).size(), 2u);
}

TEST(Appatt, TangentPathTakesTheShorterSide) {
  const Vector2d start(0.0, 0.0), goal(20.0, 0.0);
  for (double offset : {0.8, -0.8}) {
    const std::vector<Ellipse> circle{Ellipse::circle({10.0, offset}, 2.0)};
    const auto path = plan_tangent_path(start, goal, circle);
    ASSERT_GE(path.size(), 3u) << offset;
    EXPECT_TRUE(path_free(path, circle)) << offset;
    // Circle above the line: pass below, and the other way round.
    for (size_t i = 1; i + 1 < path.size(); ++i) EXPECT_LT(path[i].y() * offset, 0.0) << offset;
  }
}

TEST(Appatt, TangentPathAroundOverlappingEllipses) {
  // A wall of overlapping circles from y = -4 to 2.5 and a box ellipse behind it:
  // the tangent to the group goes round its short (upper) end.
  const std::vector<Ellipse> wall{
      Ellipse::circle({10.0, -3.0}, 1.0), Ellipse::circle({10.0, -1.5}, 1.0),
      Ellipse::circle({10.0, 0.0}, 1.0), Ellipse::circle({10.4, 1.5}, 1.0),
      Ellipse::make({14.0, 1.0}, 2.0, 0.8, 0.3)};
  const auto path = plan_tangent_path({0.0, 0.0}, {20.0, 0.0}, wall);
  EXPECT_TRUE(path_free(path, wall));
  ASSERT_GE(path.size(), 3u);
  EXPECT_EQ(path.back(), Vector2d(20.0, 0.0));
  EXPECT_GT(path[1].y(), 2.5);
}

TEST(Appatt, TangentPathKeepsThePreviousSideUnlessSwitchingIsFree) {
  // The circle sits slightly above the line: passing below is shorter.
  const Vector2d start(0.0, 0.0), goal(20.0, 0.0);
  const std::vector<Ellipse> circle{Ellipse::circle({10.0, 0.2}, 2.0)};
  const std::vector<Vector2d> previous{{-2.0, 0.0}, {10.0, 3.0}, {20.0, 0.0}};  // passed above
  TangentPlanHint hint;
  hint.previous = previous;
  TangentPlanParams p;
  EXPECT_LT(plan_tangent_path(start, goal, circle, p, hint)[1].y(), 0.0);
  p.switch_cost_m = 2.0;
  EXPECT_GT(plan_tangent_path(start, goal, circle, p, hint)[1].y(), 0.0);
  // Flying downward makes the lower side cheaper again.
  p.turn_cost_s = 3.0;
  hint.velocity = {1.0, -3.0};
  EXPECT_LT(plan_tangent_path(start, goal, circle, p, hint)[1].y(), 0.0);
}

TEST(Appatt, TangentPathDoesNotCycleInAPocket) {
  // A UAV in a pocket between three box ellipses (recorded in a ruins scene),
  // where alternating tangents used to bounce between two points.
  const auto ellipse = [](double x, double y, double a, double b, double c, double s) {
    Ellipse e = Ellipse::make({x, y}, a, b);
    e.cos_angle = c;
    e.sin_angle = s;
    return e;
  };
  const std::vector<Ellipse> pocket{ellipse(66.3289, 2.3897, 2.3094, 2.9321, -0.8951, -0.4459),
                                    ellipse(79.5884, 10.4533, 4.5399, 4.3315, 0.6839, -0.7296),
                                    ellipse(72.2225, 6.2838, 4.3622, 3.5552, -0.0951, 0.9955),
                                    ellipse(70.7007, 14.9257, 3.0852, 2.0562, -0.4452, 0.8954)};
  const auto path = plan_tangent_path({71.0621, 11.2537}, {81.5, 2.5981}, pocket);
  for (size_t i = 0; i < path.size(); ++i) {
    for (size_t j = 0; j + 1 < i; ++j)
      EXPECT_GT((path[i] - path[j]).norm(), 0.2) << i << " revisits " << j;
  }
}

TEST(Appatt, ShrinkToExcludeFreesStartAndGoal) {
  std::vector<Ellipse> e{Ellipse::circle({0.0, 0.0}, 2.0), Ellipse::circle({10.0, 0.0}, 1.0)};
  shrink_to_exclude(e, {1.0, 0.0}, {20.0, 0.0});
  EXPECT_GT(e[0].level({1.0, 0.0}), 1.0);
  EXPECT_LT(e[0].a, 1.0);
  EXPECT_EQ(e[1].a, 1.0);  // contains neither: untouched
}

TEST(Appatt, BSplineStartsAtStartFollowsPolygonAndIsSmooth) {
  // L-shaped polygon with unit spacing and a 90 degree corner at (5, 0).
  std::vector<Vector2d> control;
  for (int i = 0; i <= 5; ++i) control.emplace_back(i, 0.0);
  for (int i = 1; i <= 5; ++i) control.emplace_back(5.0, i);
  const int spp = 8;
  const auto s = sample_bspline(control, spp);
  ASSERT_EQ(s.size(), (control.size() + 1) * spp + 1);
  EXPECT_NEAR((s.front() - control.front()).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.back() - control.back()).norm(), 0.0, 1e-12);
  // Near the polygon: a uniform cubic cuts a corner by at most a third of the spacing.
  double max_dev = 0.0;
  for (const Vector2d& q : s) max_dev = std::max(max_dev, distance_to_polyline(control, q));
  EXPECT_LT(max_dev, 0.25);
  EXPECT_GT(max_dev, 0.05);  // it does round the corner
  // Smooth: no heading jump between consecutive sample segments above 15 deg.
  double max_turn = 0.0;
  for (size_t i = 1; i + 1 < s.size(); ++i) {
    const Vector2d d0 = s[i] - s[i - 1], d1 = s[i + 1] - s[i];
    if (d0.norm() < 1e-9 || d1.norm() < 1e-9) continue;
    max_turn = std::max(max_turn, std::abs(std::atan2(cross2(d0, d1), d0.dot(d1))));
  }
  EXPECT_LT(max_turn, 15.0 * M_PI / 180.0);
  // Degenerate inputs.
  EXPECT_TRUE(sample_bspline(std::vector<Vector2d>{}, spp).empty());
  EXPECT_EQ(sample_bspline(std::vector<Vector2d>{Vector2d(1, 2)}, spp).size(), 1u);
}

// ---- Parameters ----------------------------------------------------------------

TEST(Appatt, RepositoryParamsAreTheDefaults) {
  auto policy = repository_policy();
  const auto& p = dynamic_cast<const AppattPolicy&>(*policy).params();
  const AppattParams d;
  EXPECT_EQ(policy->name(), "appatt");
  EXPECT_EQ(p.replan_period, d.replan_period);
  EXPECT_EQ(p.max_expansions, d.max_expansions);
  EXPECT_DOUBLE_EQ(p.look_ahead_s, d.look_ahead_s);
  EXPECT_DOUBLE_EQ(p.cruise_frac, d.cruise_frac);
  EXPECT_DOUBLE_EQ(p.inflation_margin_m, d.inflation_margin_m);
  EXPECT_DOUBLE_EQ(p.separation_gain, d.separation_gain);
}

TEST(Appatt, ParamsFileErrorsNameKeyAndValue) {
  const std::string neg = params_error("look_ahead_s: -2.5\n");
  EXPECT_NE(neg.find("look_ahead_s"), std::string::npos) << neg;
  EXPECT_NE(neg.find("-2.5"), std::string::npos) << neg;
  const std::string range = params_error("replan_period: 0\n");
  EXPECT_NE(range.find("replan_period"), std::string::npos) << range;
  EXPECT_NE(range.find("'0'"), std::string::npos) << range;
  const std::string unknown = params_error("look_ahead: 1.0\n");
  EXPECT_NE(unknown.find("look_ahead"), std::string::npos) << unknown;
  // A good file is read.
  auto policy = make_appatt(write_tmp("good.yaml", "replan_period: 3\ncruise_frac: 0.6\n"));
  EXPECT_EQ(dynamic_cast<const AppattPolicy&>(*policy).params().replan_period, 3);
  EXPECT_DOUBLE_EQ(dynamic_cast<const AppattPolicy&>(*policy).params().cruise_frac, 0.6);
}

}  // namespace coadm::planners
