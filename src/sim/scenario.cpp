#include "sim/scenario.hpp"

#include <cmath>
#include <fmt/format.h>

#include "core/error.hpp"
#include "core/rng.hpp"

namespace coadm::sim {

namespace {

struct Placer {
  const ScenarioConfig& s;
  Vec3 start, goal;
  double clear;
  // Footprints placed so far (x, y, radius) for the gap check.
  std::vector<Eigen::Vector3d> discs;

  bool clear_of_ends(double x, double y, double r) const {
    return std::hypot(x - start.x(), y - start.y()) >= clear + r &&
           std::hypot(x - goal.x(), y - goal.y()) >= clear + r;
  }
  bool clear_of_others(double x, double y, double r) const {
    for (const auto& d : discs) {
      if (std::hypot(x - d.x(), y - d.y()) < r + d.z() + s.min_gap_m) return false;
    }
    return true;
  }
  // Samples a footprint centre in the corridor; false after many failures.
  bool sample(Rng& rng, double r, double y_half, double& x, double& y) {
    for (int attempt = 0; attempt < 2000; ++attempt) {
      x = rng.uniform(0.0, s.length_m);
      y = rng.uniform(-y_half, y_half);
      if (clear_of_ends(x, y, r) && clear_of_others(x, y, r)) {
        discs.emplace_back(x, y, r);
        return true;
      }
    }
    return false;
  }
};

int obstacle_count(const ScenarioConfig& s) {
  if (s.density_per_1000m2 > 0) {
    return static_cast<int>(std::lround(s.density_per_1000m2 * s.length_m * s.width_m / 1000.0));
  }
  return s.obstacles;
}

[[noreturn]] void cannot_place(const ScenarioConfig& s, int placed, int wanted) {
  throw UserError(fmt::format(
      "scenario {}: placed only {} of {} obstacles in {} x {} m with min_gap_m = {}; lower "
      "scenario.obstacles or min_gap_m, or enlarge length_m/width_m",
      to_string(s.type), placed, wanted, s.length_m, s.width_m, s.min_gap_m));
}

void add_forest(const ScenarioConfig& s, double top, Placer& pl, Rng& rng, geom::ObstacleField& f) {
  const int n = obstacle_count(s);
  for (int i = 0; i < n; ++i) {
    const double r = rng.uniform(s.min_radius_m, s.max_radius_m);
    double x, y;
    if (!pl.sample(rng, r, 0.5 * s.width_m, x, y)) cannot_place(s, i, n);
    // Trees rise well above the flight altitude, by default to the flight
    // area's top: they must be flown around. (The height is drawn either way,
    // so a seed places the same trunks.)
    const double drawn = s.altitude_m * rng.uniform(1.6, 2.4);
    const double h = s.tree_height == "drawn" ? drawn : top;
    f.add(geom::Cylinder{Vec3(x, y, 0.0), r, h}, s.threat_margin_m);
  }
}

void add_ruins(const ScenarioConfig& s, Placer& pl, Rng& rng, geom::ObstacleField& f) {
  const int n = obstacle_count(s);
  for (int i = 0; i < n; ++i) {
    // Debris of mixed size: half sizes in [min, max] radius, random yaw,
    // heights from low rubble (flown over) to wall remains (flown around).
    const Vec3 half(rng.uniform(s.min_radius_m, s.max_radius_m),
                    rng.uniform(s.min_radius_m, s.max_radius_m),
                    0.5 * s.altitude_m * rng.uniform(0.3, 3.0));
    const double r = half.head<2>().norm();
    double x, y;
    if (!pl.sample(rng, r, 0.5 * s.width_m, x, y)) cannot_place(s, i, n);
    f.add(geom::Box{Vec3(x, y, half.z()), half, rng.uniform(-M_PI, M_PI)}, s.threat_margin_m);
  }
}

// Two walls 1 m thick whose inner faces stand at |y| = half_width, from
// behind the start to beyond the goal and from the ground up to top: the
// mine's tunnel sides and the geofence.
constexpr double kWall = 1.0;
void add_side_walls(const ScenarioConfig& s, double half_width, double clear, double top,
                    geom::ObstacleField& f) {
  const double len = s.length_m + 4.0 * clear, cx = 0.5 * s.length_m;
  for (double side : {1.0, -1.0}) {
    f.add(geom::Box{Vec3(cx, side * (half_width + 0.5 * kWall), 0.5 * top),
                    Vec3(0.5 * len, 0.5 * kWall, 0.5 * top), 0.0},
          s.threat_margin_m);
  }
}

void add_mine(const ScenarioConfig& s, Placer& pl, Rng& rng, geom::ObstacleField& f) {
  // Tunnel: side walls and a ceiling along the whole route, pillars inside.
  const double len = s.length_m + 4.0 * pl.clear;
  const double cx = 0.5 * s.length_m, hw = 0.5 * s.width_m, top = s.tunnel_height_m;
  add_side_walls(s, hw, pl.clear, top, f);
  f.add(geom::Box{Vec3(cx, 0.0, top + 0.5 * kWall), Vec3(0.5 * len, hw + kWall, 0.5 * kWall), 0.0},
        s.threat_margin_m);
  const int n = obstacle_count(s);
  for (int i = 0; i < n; ++i) {
    const double r = rng.uniform(s.min_radius_m, s.max_radius_m) * 1.5;
    double x, y;
    if (!pl.sample(rng, r, hw - r - s.min_gap_m, x, y)) cannot_place(s, i, n);
    f.add(geom::Cylinder{Vec3(x, y, 0.0), r, top}, s.threat_margin_m);
  }
}

void add_extra(const ScenarioConfig& s, const Placer& pl, geom::ObstacleField& f) {
  for (size_t i = 0; i < s.extra.size(); ++i) {
    const ObstacleSpec& o = s.extra[i];
    const double m = o.threat_margin_m >= 0 ? o.threat_margin_m : s.threat_margin_m;
    if (o.shape == "cylinder") {
      f.add(geom::Cylinder{o.position, o.radius_m, o.height_m}, m);
    } else if (o.shape == "box") {
      f.add(geom::Box{o.position, 0.5 * o.size_m, o.yaw_deg * M_PI / 180.0}, m);
    } else if (o.shape == "sphere") {
      f.add(geom::Sphere{o.position, o.radius_m}, m);
    } else {
      geom::TriangleMesh mesh = geom::load_obj(o.file);
      for (auto& v : mesh.vertices) v += o.position;
      // A mesh must not reach into the start or goal areas.
      for (const auto& v : mesh.vertices) {
        if (!pl.clear_of_ends(v.x(), v.y(), 0.0) && v.z() > 0.05) {
          throw UserError(fmt::format(
              "scenario.extra_obstacles[{}]: mesh '{}' overlaps the start or goal area "
              "(vertex [{:.2f}, {:.2f}, {:.2f}] within {:.1f} m)",
              i, o.file, v.x(), v.y(), v.z(), pl.clear));
        }
      }
      f.add(std::move(mesh), m);
    }
  }
}

}  // namespace

Scenario generate_scenario(const WorldConfig& c, uint64_t seed) {
  const ScenarioConfig& s = c.scenario;
  Scenario sc;
  sc.seed = seed;
  sc.start = Vec3(0, 0, s.altitude_m);
  sc.goal = Vec3(s.length_m, 0, s.altitude_m);
  sc.heading = 0.0;
  sc.clear_radius = formation_radius(formation_slots(c.formation, c.episode.n_uav)) + s.clear_margin_m;
  sc.waypoints = s.waypoints;
  sc.waypoints.push_back(sc.goal);

  Rng rng(seed);
  Placer pl{s, sc.start, sc.goal, sc.clear_radius, {}};
  // The flight area's top: the geofence walls and the trees rise to it.
  const double top = c.airframe.max_altitude() + 2.0 * s.altitude_m;
  pl.discs.reserve(static_cast<size_t>(obstacle_count(s)) + 8);
  switch (s.type) {
    case ScenarioType::kForest: add_forest(s, top, pl, rng, sc.field); break;
    case ScenarioType::kRuins: add_ruins(s, pl, rng, sc.field); break;
    case ScenarioType::kMine: add_mine(s, pl, rng, sc.field); break;
    case ScenarioType::kOpen: break;
  }
  add_extra(s, pl, sc.field);
  sc.geofence_m = geofence_half_width(s);
  if (sc.geofence_m > 0) {
    // Up to above the airframe's ceiling: the walls cannot be flown over.
    add_side_walls(s, sc.geofence_m, sc.clear_radius, top, sc.field);
  }
  sc.field.build(std::max(2.0, 4.0 * s.max_radius_m));
  return sc;
}

}  // namespace coadm::sim
