# Left cornering: a 90 deg left turn of 60 m radius at 50 km/h (about 3.2 m/s^2 lateral
# acceleration in the turn), default tank 50 % water, DMTP liquid. Turn-in excites the first
# sloshing mode, the steady part holds the surface near its tilted equilibrium, the exit
# releases it. One of the observers' tuning manoeuvres (data/observer_truth.yaml).
name: left_corner
description: 90 deg left turn R = 60 m at 50 km/h, default tank 50 % water, DMTP liquid
stop_time_s: 14.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: steady_turn
  speed_kmh: 50
  radius_m: 60
  lead_in_m: 20
  turn_deg: 90
expect:
  max_path_error_m: {max: 0.5}
