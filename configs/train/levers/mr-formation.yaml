# Lever arm: the multi-rotor recipe with the formation terms four times as
# heavy (section 14).
base: ../coadm.yaml
description: "lever arm: coadm-multirotor.yaml with the formation terms four times as heavy (w_formation 0.2, w_team_formation 0.4)"
airframe: multirotor
scenario: ../../scenarios/levers/forest-formation.yaml  # the lever: progress capped at 85% of the top speed, formation terms x4
