# Lever arm (docs/results/planner-free.md): the forest of forest.yaml with the
# progress reward capped at 85% of the top speed. Measured on the shipped
# planner-free actor: it flies at its top speed (median 4.12 of 4.17 m/s, 3.97
# within 1.5 m of a trunk) where PICO cruises at 3.54 m/s; with every metre
# rewarded at any speed, the discount makes the fastest flight the best.
description: "forest scenario, progress rewarded up to 85% of the top speed"
scenario:
  type: forest
  obstacles: 30
episode:
  n_uav: 7
  sim_dt_s: 0.01
  decision_dt_s: 0.1
formation:
  shape: hexagon
reward:
  progress_speed_frac: 0.85
