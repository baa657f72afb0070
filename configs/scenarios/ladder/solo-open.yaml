# Learning ladder, rung 1: one multi-rotor in the open field (no obstacles,
# no formation to keep). The same learner as the forest; if it cannot fly one
# UAV to its goal, nothing harder will work (docs/results/ladder.md).
description: "ladder 1: one UAV, open field"
scenario:
  type: open
  obstacles: 0
episode:
  n_uav: 1
formation:
  shape: hexagon
