# Lever arm: the multi-rotor recipe with the team reward summed over the UAVs
# (the paper's Eq. 7) instead of averaged (section 14).
base: ../coadm.yaml
description: "lever arm: coadm-multirotor.yaml with the team reward summed over the UAVs (the paper's Eq. 7) instead of averaged"
airframe: multirotor
team_reward: sum          # the lever: the paper's Eq. 7
