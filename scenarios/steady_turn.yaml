# Steady turn: 100 m radius at 50 km/h (about 1.9 m/s^2 lateral acceleration), left.
name: steady_turn
description: Steady turn R = 100 m at 50 km/h, default tank 50 % water, DMTP liquid
stop_time_s: 30.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: steady_turn
  speed_kmh: 50
  radius_m: 100
  lead_in_m: 30
  turn_deg: 360
expect:
  max_path_error_m: {max: 0.5}
