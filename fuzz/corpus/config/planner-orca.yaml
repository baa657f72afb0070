# ORCA-3D planner (src/planners/orca.hpp): optimal reciprocal collision
# avoidance in 3-D velocity space. Every key below is the built-in default;
# delete a key to keep the default, change it to override. Units in the names.
description: "ORCA-3D, defaults"

yaw_gain: 1.0            # multi-rotor yaw rate toward its velocity: gain x heading error [1/s], >= 0
head_on_deg: 3.0         # approach within this angle of the line of centres passes on the right [deg], 0..45
ground_clearance_m: 1.0  # height kept above the ground z = 0 (body excluded) [m], >= 0
detour: true             # tangent guidance when the preferred direction is blocked (false: plain ORCA)
static_neighbour_frac: 0.1  # neighbours slower than this x max speed get more than half the avoidance (all at rest), 0..1
parked_radius_m: 1.0     # a neighbour this close to its own final goal slot is parked: full avoidance share [m], >= 0
fixedwing_min_speed_repair: true  # fixed-wing: an answer below min airspeed becomes the least-violating heading at min airspeed

multirotor:
  time_horizon_s: 3.0           # neighbour horizon tau [s] > 0: larger = earlier, smoother, tighter in crowds
  obstacle_time_horizon_s: 1.5  # obstacle horizon [s] > 0: approach speed <= clearance / this
  neighbour_radius_m: 1.3       # centre distance kept from neighbours [m] (crash at 0.45); 0 = 3 body radii
  cruise_speed_frac: 0.8        # cruise speed / max speed, in [0.01, 1]
  formation_gain: 0.5           # weight of formation keeping (toward the slot) vs. the goal direction, >= 0
  detour_margin_m: 0.3          # guidance tangents clear threat margin + body by this much more [m], >= 0
  goal_approach_s: 1.5          # near the final goal the preferred speed is distance / this [s]; 0 = none

fixedwing:
  time_horizon_s: 5.0           # longer than the multi-rotor's: it cannot stop and turns at most 25 deg/s
  obstacle_time_horizon_s: 5.0  # it must start turning well before an obstacle
  neighbour_radius_m: 0.0       # 0 = 3 body radii = 3.65 m (crash at 2.43)
  cruise_speed_frac: 0.85       # 7.1 m/s; the feasible band is 6.0 .. 8.33 m/s
  formation_gain: 0.3           # weaker: slot corrections cost wide turns
  detour_margin_m: 1.5          # wider tangents: its turns overshoot
  goal_approach_s: 0.0          # cannot slow below 6 m/s: no slow-down
