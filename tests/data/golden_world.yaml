# World of the golden trajectories (tests/sim/golden_test.cpp): a short
# forest flight that exercises dynamics, controller, sensing and avoidance.
description: "golden reference"
scenario:
  type: forest
  obstacles: 10
episode:
  time_limit_s: 5
reward:
  w_formation: 0.2        # the weight the golden files were recorded with
