# Rearward amplification of the ISO 14791 single sine steer (0.4 Hz, 0.15 g at the tractor)
# with the liquid frozen (rigid), quasi-static and sloshing (DMTP, TPSP): the excitation is near
# the 50 % tank's first sloshing mode (0.49 Hz).
#   slosh-cosim sweep scenarios/sweeps/iso14791_rigid_vs_sloshing.yaml
name: iso14791_rigid_vs_sloshing
description: ISO 14791 rearward amplification for a rigid, quasi-static and sloshing 50 % water load
base: ../iso14791_single_sine.yaml
cases:
  - {fluid.backend: rigid}
  - {fluid.backend: quasi-static}
  - {fluid.backend: dmtp}
  - {fluid.backend: tpsp}
metrics: [rearward_amplification, peak_ay_tractor_mps2, peak_ay_trailer_mps2, peak_LTR_trailer, peak_liquid_Mx_Nm]
plot: {x: fluid.backend}
