# APFCP: improved artificial potential field + consensus formation control.
# Formulas in src/planners/apfcp.hpp. The same values serve every seed,
# scenario and airframe (ranges scale with the airframe's sensing range).
description: "APFCP defaults"
cruise_speed_frac: 0.8   # cruise speed / max speed
saturation_m: 2.0        # attraction is bounded beyond this distance [m]
repulsion_gain: 1.5      # k_rep: repulsion at contact in units of cruise speed
influence_frac: 0.5      # rho0 = influence_frac * sensing range
sigma_frac: 0.4          # exponential scale sigma = sigma_frac * rho0
tangent_gain: 1.5        # tangential push around obstacles ahead / repulsion
consensus_gain: 0.4      # k_f of the consensus term [1/s^2]
horizon_s: 1.0           # T: v_cmd = v + T u; k_v = 1/T
separation_frac: 0.6     # neighbour repulsion inside this * formation spacing
separation_gain: 2.0     # [m/s^2]
yaw_gain: 1.0            # multi-rotor yaw toward the velocity [1/s]
fixedwing_lookahead_s: 1.0  # fixed-wing (cannot brake): obstacles seen from p + v t [s]
