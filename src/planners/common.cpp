#include "planners/common.hpp"

namespace coadm::planners {

void sensed_obstacle_points(const sim::LocalView& v, std::vector<ObstaclePoint>& out) {
  out.clear();
  const double body = v.airframe->body_radius();
  for (int id : v.sensed_obstacles) {
    ObstaclePoint p;
    p.id = id;
    p.margin = v.field->obstacle(id).threat_margin;
    p.clearance = v.field->distance(id, v.pos, &p.closest) - body - p.margin;
    out.push_back(p);
  }
}

void load_params(const std::string& file, const std::function<void(YamlMap&)>& read) {
  if (file.empty()) return;
  YamlMap m = YamlMap::load(file);
  read(m);
  std::string description;
  m.get("description", description);
  m.finish();
}

}  // namespace coadm::planners
