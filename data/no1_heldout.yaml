# Held-out fills for the fitted model families (issue: liquid models that hold at any fill):
# dataset No.1's recipe (lateral steps a_y = 1..5 m/s^2, 10 s, OpenFOAM 40 mm) at five fills
# between the fitted ones, never fitted on. Make it with:
#   slosh-cosim dataset generate data/no1_heldout.yaml --out data/no1_heldout.h5
# and score the families and the per-fill fits on it with:
#   slosh-cosim errormap data/fits/no1_step data/no1_heldout.h5 --out data/fits/no1_step/heldout
name: no1_heldout
description: held-out fills for the model families - lateral steps, default tank, OpenFOAM 40 mm
tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0, liquid: {density_kgpm3: 1000.0}}
fills: [0.33, 0.45, 0.55, 0.67, 0.82]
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
