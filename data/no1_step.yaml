# Dataset No.1 of the seed (section 4.1): lateral acceleration steps a_y = 1..5 m/s^2 at six
# fills, 10 s each (about five first-mode periods of free sloshing after the step), through
# OpenFOAM interFoam on a 40 mm staircase mesh of the default tank (see data/README.md for
# why 40 mm is enough). Make it with:
#   slosh-cosim dataset generate data/no1_step.yaml --out data/no1_step.h5
name: no1_step
description: seed dataset No.1 - lateral step excitation, default tank, OpenFOAM 40 mm
tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0, liquid: {density_kgpm3: 1000.0}}
fills: [0.25, 0.40, 0.50, 0.60, 0.75, 0.90]
rate_Hz: 50
excitation:
  - {type: step, amplitudes_mps2: [1, 2, 3, 4, 5], duration_s: 10}
fluid:
  backend: openfoam
  cell_size_m: 0.04
  n_procs: 1
  timeout_s: 300
  write_interval_s: 10.0
  max_time_s: 30
  keep_case: false
