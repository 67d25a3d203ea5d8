# Single lane change: 3.5 m over 60 m at 80 km/h (highway lane change, evasive side).
name: slc
description: Single lane change at 80 km/h, default tank 50 % water, DMTP liquid
stop_time_s: 12.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: slc
  shape: cosine   # the path the shipped CFD truths and figures were made on (default: quintic)
  speed_kmh: 80
  offset_m: 3.5
  change_length_m: 60
  lead_in_m: 30
expect:
  max_path_error_m: {max: 0.5}
