# Mesh check for the shipped datasets: No.1's steps (1..5 m/s^2) at 25 % and 50 % on a 20 mm
# mesh (4x the cells of the datasets' 40 mm, ~8x the cost). data/README.md compares them with
# the same cases of no1_step.h5 and the models fitted to each. Make it with:
#   slosh-cosim dataset generate data/resolution_20mm.yaml --out data/resolution_20mm.h5
name: resolution_20mm
description: mesh check - No.1 cases at fills 25 and 50 % at 20 mm cells
tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0, liquid: {density_kgpm3: 1000.0}}
fills: [0.25, 0.50]
rate_Hz: 50
excitation:
  - {type: step, amplitudes_mps2: [1, 2, 3, 4, 5], duration_s: 10}
fluid:
  backend: openfoam
  cell_size_m: 0.02
  n_procs: 1
  timeout_s: 300
  write_interval_s: 10.0
  max_time_s: 30
  keep_case: false
