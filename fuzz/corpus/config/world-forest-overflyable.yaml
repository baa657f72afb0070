# The forest of forest.yaml with the geofence but trunks 16-24 m tall
# (tree_height: drawn): the world of the results of 2026-12-22 before 08:00
# (docs/results/planner-free.md sections 8 and 10), where a swarm that climbs
# above 16-24 m passes over the shorter trunks instead of between them.
# Kept to reproduce those results; new results use forest.yaml.
description: "forest scenario, geofence, trunks that can be flown over (results of 2026-12-22 before 08:00)"
scenario:
  type: forest
  obstacles: 30
  tree_height: drawn
episode:
  n_uav: 7
  sim_dt_s: 0.01
  decision_dt_s: 0.1
formation:
  shape: hexagon
