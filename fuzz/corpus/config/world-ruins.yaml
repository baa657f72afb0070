# Random boxes of mixed size and yaw (debris, wall remains).
# Keys not given take the airframe-scaled defaults of default_world_config
# (src/sim/config.cpp): the fixed-wing gets a larger scene, 10 m spacing and
# a 40 m sensing range. Override any key here or copy this file.
description: "ruins scenario"
scenario:
  type: ruins
  obstacles: 30          # N_obs; the paper sweeps 10..50
episode:
  n_uav: 7
  sim_dt_s: 0.01          # Table 4 simulation_stepsize
  decision_dt_s: 0.1      # whole multiple of sim_dt_s
formation:
  shape: hexagon          # hexagon | line | v | grid | custom
