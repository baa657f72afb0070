# Tuning arm of MA2D3QN (../ma2d3qn.yaml) on the multi-rotor: the
# Q-networks' learning rate of Table 4, 3e-4, instead of the recipe's 1e-3
# (which this arm's first run chose: docs/results/baselines-tuning),
# everything else the recipe's. scripts/baseline_tuning.sh trains it beside
# the recipe on validation seeds.
base: ../ma2d3qn.yaml
description: "ma2d3qn, multirotor, tuning arm: the Q-networks' learning rate 3e-4, Table 4's (1e-3 in ma2d3qn.yaml)"
airframe: multirotor
critic_learning_rate: 0.0003  # the Q-networks' rate for the value-based methods
