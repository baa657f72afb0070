# Lever arm: the multi-rotor recipe without its curriculum over obstacle
# density (section 14).
base: ../coadm.yaml
description: "lever arm: coadm-multirotor.yaml without the curriculum over obstacle density (every training world has the scenario's count from the start)"
airframe: multirotor
curriculum_steps: 0       # the lever: off
