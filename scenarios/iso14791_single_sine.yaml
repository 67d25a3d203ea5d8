# Rearward amplification in the single sine steer of ISO 14791 (open loop, so no driver model
# enters the ratio): at 88 km/h one period of a 0.4 Hz steering-wheel sine, its amplitude
# (26 deg) set so that the tractor's peak lateral acceleration is 0.15 g (the tests' linear
# range). Rearward amplification: the trailer's peak lateral acceleration over the tractor's
# (metric rearward_amplification). Default tank at 50 %, DMTP liquid; compare the liquid
# frozen / quasi-static / sloshing with
#   slosh-cosim sweep scenarios/sweeps/iso14791_rigid_vs_sloshing.yaml
name: iso14791_single_sine
description: ISO 14791 single sine steer, 88 km/h, 0.4 Hz, 0.15 g tractor, default tank 50 % water, DMTP liquid
stop_time_s: 10.0
tank: {fill: 0.5}
fluid: {backend: dmtp}
manoeuvre: {type: sine_steer, speed_kmh: 88, amplitude_deg: 26, frequency_Hz: 0.4, cycles: 1, start_s: 1.0}
expect:
  peak_ay_tractor_mps2: {min: 1.32, max: 1.62}   # 0.15 g +- 10 %: the test's excitation level
