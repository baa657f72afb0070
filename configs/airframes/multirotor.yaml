# Multi-rotor airframe (Table 3 of the paper). Keys not given keep the
# preset values of src/sim/airframe.hpp, where each derived constant has its
# derivation. Units are in the key names.
type: multirotor
physics:
  gravity: true
  drag: true
  motor_lag: true
multirotor:
  # --- Table 3 ---
  max_speed_kmh: 15
  max_altitude_m: 100
  size_m: [0.35, 0.28, 0.11]
  mass_kg: 1.05
  drag_coefficient: 0.48
  max_angular_rate_dps: 200
  # --- derived (see airframe.hpp) ---
  max_rotor_speed_rps: 1000
  motor_time_constant_s: 0.02
  max_climb_rate_mps: 2.0
  max_tilt_deg: 35
