# Lever arm: mr-base.yaml with 5-step TD targets (section 5).
base: mr-base.yaml
description: "lever arm: the planner-free multirotor configuration with 5-step TD targets"
n_step: 5
