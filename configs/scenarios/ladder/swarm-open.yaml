# Learning ladder, rung 2: the seven-UAV hexagon in the open field: formation
# and UAV-UAV conflicts without obstacles (docs/results/ladder.md).
description: "ladder 2: swarm, open field"
scenario:
  type: open
  obstacles: 0
episode:
  n_uav: 7
formation:
  shape: hexagon
