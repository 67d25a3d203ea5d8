# Double lane change (change, hold, change back), ISO 3888 / ISO 14791 style layout for a
# heavy vehicle: 3.5 m offset, 40 m change, 40 m hold, 40 m back, at 60 km/h.
name: dlc
description: Double lane change at 60 km/h, default tank 50 % water, DMTP liquid
stop_time_s: 15.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: dlc
  shape: cosine   # the path the shipped CFD truths and figures were made on (default: quintic)
  speed_kmh: 60
  offset_m: 3.5
  change_length_m: 40
  hold_length_m: 40
  return_length_m: 40
  lead_in_m: 30
gates:
  - {name: entry, x_m: 20, y_min_m: -0.75, y_max_m: 0.75}
  - {name: offset lane, x_m: 90, y_min_m: 2.5, y_max_m: 4.5}
  - {name: exit, x_m: 170, y_min_m: -0.75, y_max_m: 0.75}
expect:
  max_path_error_m: {max: 0.5}
  gates_failed: {max: 0}
