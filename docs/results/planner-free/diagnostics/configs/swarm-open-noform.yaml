description: "diagnostic: swarm, open field, no formation or team terms"
scenario:
  type: open
  obstacles: 0
episode:
  n_uav: 7
formation:
  shape: hexagon
reward:
  w_formation: 0
  w_team_formation: 0
  w_team_conflict: 0
  team_arrival_bonus: 0
