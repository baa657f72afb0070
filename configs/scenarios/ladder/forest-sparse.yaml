# Learning ladder, rung 3: the swarm in a sparse forest (5 trees); rung 4 is
# configs/scenarios/forest.yaml at 20 obstacles (docs/results/ladder.md).
description: "ladder 3: swarm, sparse forest"
scenario:
  type: forest
  obstacles: 5
episode:
  n_uav: 7
formation:
  shape: hexagon
