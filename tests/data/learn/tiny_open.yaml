# The learning smoke test's world: two multi-rotors abreast, open field,
# 12 m to the goal, 15 s episodes.
description: "tiny open field, 2 UAVs"
scenario:
  type: open
  obstacles: 0
  length_m: 12
  width_m: 12
episode:
  n_uav: 2
  time_limit_s: 15
formation:
  shape: line
  spacing_m: 3
