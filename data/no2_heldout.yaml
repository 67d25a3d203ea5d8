# Held-out fills for the model families under sines (issue: liquid models that hold at any
# fill): dataset No.2's recipe (lateral sines a_y = A sin(2 pi t / T), OpenFOAM 40 mm) at the
# five fills of no1_heldout, never fitted on, on a subset of No.2's conditions (A = 1, 3, 5 m/s^2;
# T = 6, 4, 2 s: off resonance to resonance). Make it with:
#   slosh-cosim dataset generate data/no2_heldout.yaml --out data/no2_heldout.h5 --workers 2
name: no2_heldout
description: held-out fills for the model families - lateral sines, default tank, OpenFOAM 40 mm
tank: {a_m: 1.24, b_m: 0.90, length_m: 11.0, liquid: {density_kgpm3: 1000.0}}
fills: [0.33, 0.45, 0.55, 0.67, 0.82]
rate_Hz: 50
excitation:
  - {type: sine, amplitudes_mps2: [1, 3, 5], periods_s: [6, 4, 2], duration_s: 10, min_periods: 2}
fluid:
  backend: openfoam
  cell_size_m: 0.04
  n_procs: 1
  timeout_s: 300
  write_interval_s: 10.0
  max_time_s: 30
  keep_case: false
