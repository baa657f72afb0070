# Lever arm of section 10: the recipe with 20,000-decision pools, the
# exponential average of the actor weights evaluated beside the live actor.
base: ../coadm.yaml
description: "lever arm: coadm-multirotor.yaml with an exponential average of the actor weights (actor_ema 0.9995) evaluated beside the live actor"
airframe: multirotor
safety_buffer: 20000
danger_buffer: 20000
