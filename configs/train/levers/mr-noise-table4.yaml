# Lever arm: the multi-rotor recipe with Table 4's network noise, 0.8 and
# constant (section 14).
base: ../coadm.yaml
description: "lever arm: coadm-multirotor.yaml with Table 4's network noise 0.8, constant (the file's lever: 0.3 decaying to 0 over 300,000 decisions)"
airframe: multirotor
network_noise: 0.8        # the lever: Table 4's value
noise_decay_steps: 0      # constant
