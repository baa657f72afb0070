# Lever arm: the multi-rotor recipe with its learning rates decaying to a
# tenth over the second million world decisions (written, not yet measured).
base: ../coadm.yaml
description: "lever arm: coadm-multirotor.yaml with its learning rates decaying to a tenth over the second million world decisions"
airframe: multirotor
lr_decay_from: 1000000
lr_decay_steps: 1000000
lr_final_scale: 0.1
