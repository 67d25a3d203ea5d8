# A 6-case example sweep on the CI smoke scenario: fill x lane-change offset (3 x 2).
# slosh-cosim sweep scenarios/sweeps/smoke_sweep.yaml   (a 2-worker LocalCluster; ~10-20 s here)
# Speed is not an axis here: the smoke scenario drives a speed_profile (which overrides
# manoeuvre.speed_kmh) and starts the manoeuvre at 65 km/h.
name: smoke_sweep
description: peak trailer LTR vs fill and lane-change offset, DMTP liquid, 6 s runs
base: ../smoke.yaml
set:
  expect: {}            # a parameter study reports metrics; no pass/fail bounds per case
axes:
  tank.fill: [0.3, 0.5, 0.7]
  manoeuvre.offset_m: [2.5, 3.5]
metrics: [peak_LTR_trailer, peak_ay_trailer_mps2, peak_liquid_Mx_Nm]
plot: {x: tank.fill, hue: manoeuvre.offset_m}
