# Step steer (ISO 7401 style, open loop): 60 deg at the steering wheel in 0.25 s, 60 km/h.
name: step_steer
description: Step steer 60 deg steering-wheel angle at 60 km/h, default tank 50 % water, DMTP liquid
stop_time_s: 10.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: step_steer
  speed_kmh: 60
  steering_wheel_deg: 60
  start_s: 1.0
  ramp_s: 0.25
events:
  - {name: wheel lift, when: {signal: wheel_lift, op: ">", value: 0.5}, do: stop}
