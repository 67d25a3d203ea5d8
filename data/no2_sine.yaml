# Dataset No.2 of the seed (section 4.2): sinusoidal lateral acceleration a_y = A sin(2 pi t/T),
# A = 1..5 m/s^2, T = 10/8/6/4/2 s, at six fills (150 cases); each case lasts 10 s or two
# periods, whichever is longer. Same solver settings as No.1. Make it with:
#   slosh-cosim dataset generate data/no2_sine.yaml --out data/no2_sine.h5
name: no2_sine
description: seed dataset No.2 - sinusoidal lateral excitation, default tank, OpenFOAM 40 mm
tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0, liquid: {density_kgpm3: 1000.0}}
fills: [0.25, 0.40, 0.50, 0.60, 0.75, 0.90]
rate_Hz: 50
excitation:
  - {type: sine, amplitudes_mps2: [1, 2, 3, 4, 5], periods_s: [10, 8, 6, 4, 2], duration_s: 10, min_periods: 2}
fluid:
  backend: openfoam
  cell_size_m: 0.04
  n_procs: 1
  timeout_s: 300
  write_interval_s: 10.0
  max_time_s: 30
  keep_case: false
