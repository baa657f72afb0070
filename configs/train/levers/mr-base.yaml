# Lever base (sections 2-5 of docs/results/planner-free.md): the planner-free
# multi-rotor recipe before the levers measured since, one-step TD targets,
# 20,000-decision pools, no weight average, the uncapped forest.
base: ../coadm.yaml
description: "lever base: the planner-free multirotor configuration before the n-step lever (one-step TD targets)"
airframe: multirotor
scenario: ../../scenarios/forest.yaml
n_step: 1
safety_buffer: 20000
danger_buffer: 20000
actor_ema: 0
eval_episodes: 10
