# APPATT baseline (src/planners/appatt.hpp): elliptical tangent-graph planning
# with target guidance, B-spline smoothing and look-ahead tracking. Every key
# with its built-in default; absent keys keep the default. Distances scale
# with the airframe: "_s" lengths are seconds of cruise flight.
description: APPATT defaults (Liu et al. elliptical tangent graph)

# --- local map ---
inflation_margin_m: 0.1   # clearance added to threat margin + body radius [m]; larger closes gaps
turn_allowance: 0.0       # fixed-wing: extra inflation as a fraction of its turn radius at cruise [-];
                          # off: it closes the gaps of fixed-wing forests and ruins (more crashes)

# --- tangent planning ---
tangent_push: 0.1         # tangents to the ellipse scaled by 1 + this, tangent point pushed out
                          # radially by another 1 + this [-] (0.001 .. 1)
max_expansions: 8         # tangent points per plan (0 .. 64); more is slower
max_group: 6              # overlapping/blocking ellipses merged into one group per side (1 .. 16)
turn_cost: 1.0            # side choice: + this * speed * first turn angle * turn time (fixed-wing
                          # 1 / max turn rate, multi-rotor 1 / velocity gain) to the side's length [-]
switch_cost_s: 1.0        # side choice: + this * cruise [m] for leaving the side the previous plan
                          # passed an obstacle on (hysteresis) [s of cruise]

# --- smoothing ---
control_spacing_s: 0.5    # max B-spline control-point spacing [s of cruise]; smaller cuts corners less
spline_samples: 4         # B-spline samples per span (1 .. 64)
horizon_ranges: 2.0       # smoothed path length [sensing ranges]

# --- tracking ---
look_ahead_s: 1.0         # look-ahead distance [s of cruise]; larger is smoother, smaller tighter
cruise_frac: 0.8          # cruise speed / max speed (0.05 .. 1)
turn_slowdown: 1.0        # speed x max(0.4, 1 - this * (1 - cos(turn))), turn = angle from the
                          # velocity to the desired direction [-]
arrive_gain: 0.8          # multi-rotor: speed <= this * goal distance [1/s]
altitude_gain: 1.0        # climb rate per altitude error [1/s]
yaw_gain: 1.0             # multi-rotor: yaw rate per heading error [1/s]

# --- replanning ---
replan_period: 5          # replan every this many decisions (>= 1; 1 = every decision)
replan_deviation_s: 1.0   # replan when farther than this from the path [s of cruise]

# --- neighbour separation ---
separation_frac: 0.3      # separation radius (surface gap) / formation spacing [-]; larger pushes
                          # neighbours into obstacles in tight places
separation_gain: 1.0      # push at zero gap / cruise speed [-]
separation_horizon_s: 1.0 # closest approach predicted this far ahead [s]

# --- keep-out ---
keep_out_gain: 2.0        # inside an inflated zone: inward velocity removed, outward push of
                          # this * cruise * depth (depth = 1 - ellipse level) [-]
