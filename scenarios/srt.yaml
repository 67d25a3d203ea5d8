# Static rollover threshold (SRT), the steady-state circular test: a 100 m circle driven with
# the speed ramped slowly (0.43 km/h per s, quasi-steady) until the first wheel lifts off; the
# run stops there and reports `ay_at_wheel_lift_g` (trailer lateral acceleration at the first
# lift, in g). Default tank 50 % water, DMTP liquid. Rigid vs sloshing liquid:
#   slosh-cosim sweep scenarios/sweeps/srt_rigid_vs_sloshing.yaml
name: srt
description: Steady-state circular test R = 100 m, speed ramp 50 -> 110 km/h until first wheel lift, DMTP liquid
stop_time_s: 150.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: steady_turn
  radius_m: 100
  lead_in_m: 30
  turn_deg: 3600
  speed_kmh: 50
  speed_profile: [[0, 50], [10, 50], [150, 110]]
events:
  - {name: first wheel lift, when: {signal: wheel_lift, op: ">", value: 0.5}, do: stop}
outputs: {rate_Hz: 20, checkpoint_every_s: 10}
expect:
  ay_at_wheel_lift_g: {min: 0.3, max: 0.7}
