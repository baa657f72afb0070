# Lever arm: the fixed-wing recipe in a world whose time penalty outweighs the
# rewards of merely flying, so loitering at the goal never pays (section 12).
base: ../coadm.yaml
description: "lever arm: coadm-fixedwing.yaml in a world whose time penalty outweighs the rewards of merely flying (loitering at the goal never pays)"
airframe: fixedwing
scenario: ../../scenarios/levers/forest-no-loiter.yaml  # the lever: time_penalty 0.15 (forest.yaml: 0.01)
