# Fixed-wing airframe (Table 3 of the paper), coordinated-turn point mass.
type: fixedwing
physics:
  gravity: true
  drag: true
fixedwing:
  # --- Table 3 ---
  max_speed_kmh: 30
  max_altitude_m: 250
  size_m: [2.43, 1.45, 0.18]
  mass_kg: 3.2
  drag_coefficient: 0.054
  max_turn_rate_dps: 25
  # --- derived (see airframe.hpp) ---
  wing_area_m2: 0.8
  min_speed_mps: 6.0
  max_bank_deg: 35
  max_climb_angle_deg: 8
  max_descent_angle_deg: 10
