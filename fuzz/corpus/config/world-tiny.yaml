# A small swarm for pipeline checks (`coadm experiment paper --quick`): the
# forest scenario's airframe-scaled scene with three UAVs in a line instead of
# seven (three: the formation similarity needs more than one distance). Not a
# benchmark world.
description: "forest, 3 UAVs"
scenario:
  type: forest
  obstacles: 10
episode:
  n_uav: 3
formation:
  shape: line
