# Rearward amplification in the single lane change of SAE J2179 (ISO 14791's lane change is
# of the same kind): at 88 km/h the tractor's front axle follows a path whose lateral
# acceleration is one sine period of 2.5 s (0.4 Hz) and 0.15 g peak, an offset of
# 0.15 g (2.5 s)^2 / (2 pi) = 1.464 m over 88 km/h x 2.5 s = 61.1 m. Rearward amplification:
# the trailer's peak lateral acceleration over the tractor's (metric rearward_amplification).
# The driver is quicker than the default one (tuned for 45-60 m lane changes at 70-80 km/h:
# with it the front axle smooths this 2.5 s path to 0.09 g and overshoots it by 0.16 m): with
# 0.3 s feedforward and 0.5 s preview the path error stays at 0.21 m and the tractor reaches
# 0.95 x 0.15 g. The ratio depends on the driver (0.6-1.5 over plausible tunings here), which
# is why scenarios/iso14791_single_sine.yaml measures it open loop. Default tank at 50 %.
name: j2179_rearward_amplification
description: SAE J2179 single lane change, 88 km/h, 0.15 g at 0.4 Hz, default tank 50 % water, DMTP liquid
stop_time_s: 10.0
tank: {fill: 0.5}
driver: {feedforward_time_s: 0.3, preview_time_s: 0.5}
fluid: {backend: dmtp}
manoeuvre:
  type: slc
  shape: sine
  speed_kmh: 88
  offset_m: 1.464
  change_length_m: 61.11
  lead_in_m: 30
expect:
  max_path_error_m: {max: 0.3}
  peak_ay_tractor_mps2: {min: 1.32, max: 1.62}   # the path's 0.15 g = 1.47 m/s^2 +- 10 %
