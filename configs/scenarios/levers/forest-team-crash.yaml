# Lever arm (docs/results/planner-free.md): the forest of forest.yaml with the
# swarm's lost success in the team reward: each UAV crash costs the team
# team_crash_penalty once, on top of the UAV's own crash_penalty. With the team
# reward as the mean over the UAVs, a crash otherwise weighs 20/7 against a
# return of about 240: the critic has little to tell the safer swarm by.
description: "forest scenario, team reward with the swarm's loss on a crash"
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
  team_crash_penalty: 40.0
