# Lever arm (docs/results/planner-free.md section 12): the forest of forest.yaml
# with a time penalty that outweighs the rewards a UAV collects by merely
# flying. Measured on the planner-free fixed-wing of section 12: its late UAVs
# circle their goals at 6-11 m for about 100 s and earn +0.089 per decision
# there (the speed and angular terms, at most 0.1 + 0.05, are paid whatever the
# UAV achieves), about 9 discounted against the goal bonus's 10: arriving is
# worth no more than loitering. With time_penalty 0.15 (default 0.01) a decision
# that makes no progress pays at most 0 (the obstacle term's alignment aside).
description: "forest scenario, time penalty 0.15 per decision (loitering never pays)"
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
  time_penalty: 0.15
