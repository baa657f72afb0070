# Lever arm (docs/results/planner-free.md): the progress cap of
# forest-progress-cap.yaml, and the speed term's optimum moved to the cap on
# the velocity: v* = 85% of the top speed pointing at the goal slot. With the
# cap alone a flight at the top speed up to 32 degrees off its goal line earns
# as much progress as the straight one at 85%, and the speed term looked at
# speeds only, so nothing rewarded the straight line (the capped actor flew
# 24 m more than PICO per UAV at 20 obstacles, CT +28%).
description: "forest scenario, progress up to 85% of the top speed, speed term on the velocity toward the goal at 85%"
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
  optimal_speed_frac: 0.85
  speed_term: velocity
