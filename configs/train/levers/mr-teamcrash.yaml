# Lever arm: mr-nstep5.yaml with the swarm's loss on a crash in the team
# reward (team_crash_penalty 40; rejected, section 6).
base: mr-nstep5.yaml
description: "lever arm: mr-nstep5.yaml with the swarm's loss on a crash in the team reward (team_crash_penalty 40)"
scenario: ../../scenarios/levers/forest-team-crash.yaml
