# Tuning arm of QMIX (../qmix.yaml) on the multi-rotor: the Q-networks'
# learning rate 1e-3 instead of 3e-4, everything else the recipe's.
# scripts/baseline_tuning.sh trains it beside the recipe on validation seeds.
base: ../qmix.yaml
description: "qmix, multirotor, tuning arm: the Q-networks' learning rate 1e-3 (3e-4 in qmix.yaml)"
airframe: multirotor
critic_learning_rate: 0.001   # the Q-networks' rate for the value-based methods
