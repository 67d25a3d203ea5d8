# Static rollover threshold with the liquid frozen (rigid), quasi-static and sloshing (DMTP):
# the liquid's shift towards the outside of the turn lowers the threshold; the ramp is slow
# enough that the DMTP and the quasi-static liquid agree (tests/test_vehicle_tests.py).
#   slosh-cosim sweep scenarios/sweeps/srt_rigid_vs_sloshing.yaml
name: srt_rigid_vs_sloshing
description: SRT (first wheel lift) for a rigid, quasi-static and sloshing 50 % water load
base: ../srt.yaml
cases:
  - {fluid.backend: rigid}
  - {fluid.backend: quasi-static}
  - {fluid.backend: dmtp}
metrics: [ay_at_wheel_lift_g, wheel_lift_time_s, peak_LTR_trailer]
plot: {x: fluid.backend}
