# The forest of forest.yaml with its flanks open (geofence_m: 0): the world of
# every forest result dated before 2026-12-22, where a swarm could fly around
# the trees instead of between them (docs/results/planner-free.md section 7).
# Kept to reproduce those results; new results use the bounded forest.yaml.
description: "forest scenario, unbounded flanks (results before 2026-12-22)"
scenario:
  type: forest
  obstacles: 30
  geofence_m: 0
episode:
  n_uav: 7
  sim_dt_s: 0.01
  decision_dt_s: 0.1
formation:
  shape: hexagon
