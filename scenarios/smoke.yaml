# A few seconds for CI smoke tests: the start of the consecutive double lane change, started
# by a state event when the truck has accelerated to 65 km/h.
name: smoke
description: Smoke test - speed-triggered lane change, DMTP liquid, 6 s
stop_time_s: 6.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: slc
  shape: cosine   # the path the shipped CFD truths and figures were made on (default: quintic)
  speed_kmh: 70
  speed_profile: [[0.0, 60.0], [2.0, 70.0], [6.0, 70.0]]
  offset_m: 3.5
  change_length_m: 60
  lead_in_m: 10
events:
  - {name: start at 65 km/h, when: {signal: tractor_speed_mps, op: ">=", value: 18.06}, do: start_manoeuvre}
  - {name: rollover guard, when: {signal: LTR_trailer, op: ">", value: 0.95, abs: true}, do: stop}
expect:
  max_path_error_m: {max: 0.5}
  peak_LTR_trailer: {max: 0.8}
