# Lever arm: mr-nstep5.yaml with the progress reward capped at 85% of the top
# speed (section 6).
base: mr-nstep5.yaml
description: "lever arm: mr-nstep5.yaml with the progress reward capped at 85% of the top speed"
scenario: ../../scenarios/levers/forest-progress-cap.yaml
