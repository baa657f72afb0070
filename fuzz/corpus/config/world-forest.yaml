# Random tree trunks (vertical cylinders) in a corridor from start to goal.
# Keys not given take the airframe-scaled defaults of default_world_config
# (src/sim/config.cpp): the fixed-wing gets a larger scene, 10 m spacing and
# a 40 m sensing range. Override any key here or copy this file.
description: "forest scenario"
scenario:
  type: forest
  obstacles: 30          # N_obs; the paper sweeps 10..50
  # geofence_m: the flight area's walls at |y| = this (default width_m / 2 +
  # max_radius_m + min_gap_m, beside the trees; 0: open flanks that let a
  # swarm fly around the forest)
  # tree_height: ceiling (default: every trunk rises to the flight area's top,
  # so trees are flown around, never over) | drawn (16-24 m at the
  # multi-rotor's 10 m altitude: a swarm can climb over the shorter ones)
episode:
  n_uav: 7
  sim_dt_s: 0.01          # Table 4 simulation_stepsize
  decision_dt_s: 0.1      # whole multiple of sim_dt_s
formation:
  shape: hexagon          # hexagon | line | v | grid | custom
