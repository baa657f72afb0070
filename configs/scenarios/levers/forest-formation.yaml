# Lever arm (docs/results/planner-free.md section 11): the world of
# forest-progress-cap.yaml with the formation terms four times as heavy. With
# the defaults (w_formation 0.05, w_team_formation 0.1) holding the formation is
# worth at most 0.1 + 0.1 per decision against up to 0.85 for progress; the
# planner-free swarms of section 11 reach their goals but hold their shape worse
# than PICO (VSSIM 0.15-0.27 against 0.085 at 20 obstacles).
description: "forest scenario, progress capped at 85% of the top speed, formation terms x4"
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
  w_formation: 0.2
  w_team_formation: 0.4
