# Lever arm: mr-progress-cap.yaml with the speed term on the velocity toward
# the goal at the cap (written, not yet measured).
base: mr-progress-cap.yaml
description: "lever arm: mr-progress-cap.yaml with the speed term on the velocity toward the goal at the cap (85% of the top speed)"
scenario: ../../scenarios/levers/forest-straight-approach.yaml
