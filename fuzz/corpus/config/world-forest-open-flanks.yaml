# The forest of forest.yaml with its flanks open (geofence_m: 0): the world of
# every forest result dated before 2026-12-22, where a swarm could fly around
# the trees instead of between them (docs/results/planner-free.md section 7).
# Its trunks are 16-24 m tall (tree_height: drawn), as they were then. Kept to
# reproduce those results; new results use forest.yaml (walls, trees to the
# flight area's top).
description: "forest scenario, unbounded flanks (results before 2026-12-22)"
scenario:
  type: forest
  obstacles: 30
  geofence_m: 0
  tree_height: drawn
episode:
  n_uav: 7
  sim_dt_s: 0.01
  decision_dt_s: 0.1
formation:
  shape: hexagon
