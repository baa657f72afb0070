# PICO: receding-horizon trajectory optimization with a normalized-Laplacian
# formation-similarity cost, solved with NLopt. Formulas in
# src/planners/pico.hpp. The same values serve every seed, scenario and
# airframe (lengths scale with the formation spacing, the horizon with the
# sensing range). Every key below is at its default.
description: "PICO defaults"
# --- Horizon ---
segments: 6                # H: plan segments (more: finer plans, slower)
horizon_range_frac: 1.0    # T = frac * sensing range / max speed [s] (2.4 s multi-rotor, 4.8 s fixed-wing)
replan_every: 1            # decisions between optimizations (>1: cheaper, staler)
# --- Cost weights (dimensionless) ---
w_formation: 6.0           # formation similarity (mean over the segment ends)
w_obstacle: 10.0           # obstacles and ground closer than d_safe (mean over ends and mid-points)
w_threat: 100.0            # inside obstacles' threat zones: barrier of penetration / margin, 10 x this at contact
w_separation: 30.0         # neighbours closer than d_sep
w_smooth: 0.2              # change of commanded velocity, / max speed^2
w_progress: 3.0            # distance to the cruise carrots toward the goal slot, / cruise reach
w_speed: 20.0              # multi-rotor: speed above max speed
# --- Shapes ---
formation_fade: 1.0        # formation weight x min(1, goal distance / (fade x cruise reach)); 0: no fading
sigma: 1.0                 # Laplacian edge weight exp(-(d/mean d)^2 / sigma^2)
safe_frac: 0.2             # d_safe = safe_frac * spacing beyond the threat margin
separation_frac: 0.35      # d_sep = separation_frac * spacing between bodies
cruise_frac: 0.85          # v_cruise = cruise_frac * max speed
min_altitude_m: 2.0        # ground clearance where the ground term starts [m]
go_around_frac: 0.5        # fixed-wing: fly straight on while the goal is deeper than this x spacing inside a tightest turning circle
yaw_gain: 1.0              # multi-rotor: yaw rate toward the velocity [1/s]
velocity_tau_s: 0.5        # multi-rotor: first-order velocity-loop lag of the prediction [s] (0: none)
# --- Solver ---
algorithm: LD_LBFGS        # NLopt: LD_LBFGS LD_SLSQP LD_MMA LD_CCSAQ LD_TNEWTON_PRECOND_RESTART LN_BOBYQA LN_COBYLA LN_SBPLX LN_NELDERMEAD
max_evals: 40              # objective evaluations per optimization (deterministic cap)
max_time_ms: 0.0           # wall-clock cap per optimization, 0: none (makes runs machine-dependent)
xtol_rel: 1.0e-4           # relative step tolerance
seed_fan: 9                # seed plans in the fan (velocity headings / turn rates), compared before the solver
seed_fan_deg: 120.0        # multi-rotor: half-width of the heading fan about the goal direction [deg]
seed_slow_frac: 0.4        # each fan member again at this x cruise (fixed-wing: min speed); 0: none
