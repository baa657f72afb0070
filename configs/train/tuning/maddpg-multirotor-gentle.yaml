# Tuning arm of MADDPG (../maddpg.yaml) on the multi-rotor: a gentler actor,
# learning rate 1e-4 and action noise 0.1 instead of 3e-4 and 0.2, everything
# else the recipe's. scripts/baseline_tuning.sh trains it beside the recipe
# on validation seeds.
base: ../maddpg.yaml
description: "maddpg, multirotor, tuning arm: actor learning rate 1e-4 and action noise 0.1 (3e-4 and 0.2 in maddpg.yaml)"
airframe: multirotor
actor_learning_rate: 0.0001
network_noise: 0.1
