# Tuning arm of MA2D3QN (../ma2d3qn.yaml) on the multi-rotor: the
# Q-networks' learning rate 1e-3 instead of 3e-4, everything else the
# recipe's. scripts/baseline_tuning.sh trains it beside the recipe on
# validation seeds.
base: ../ma2d3qn.yaml
description: "ma2d3qn, multirotor, tuning arm: the Q-networks' learning rate 1e-3 (3e-4 in ma2d3qn.yaml)"
airframe: multirotor
critic_learning_rate: 0.001   # the Q-networks' rate for the value-based methods
