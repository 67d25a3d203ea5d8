# sp fitted to no1_step at fill 0.9 by slosh-cosim fit (2026-12-22T14:16:40+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.9
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.06814249327684145
default_loss: 0.20773959043997403
restart_losses:
- 0.06814249327860966
- 0.06814249327703281
- 0.06814249327693751
- 0.06814249327726994
- 0.06814249327722705
- 0.06814249327684145
- 0.06814249327739723
- 0.06814249327758845
dataset:
  name: no1_step
  path: data/no1_step.h5
  created: '2026-12-13T22:05:15+00:00'
  fluid:
    backend: openfoam
    cell_size_m: 0.04
    n_procs: 1
    timeout_s: 300
    write_interval_s: 10.0
    max_time_s: 30
    keep_case: false
  cases:
  - f90_step_a1
  - f90_step_a2
  - f90_step_a3
  - f90_step_a4
  - f90_step_a5
settings:
  restarts: 8
  seed: 0
  popsize: 10
  maxiter: 150
  tol: 0.0001
  mutation:
  - 0.5
  - 1.0
  recombination: 0.7
  polish: true
  nsub: 2
  damping: linear
  weights: case
  hardening: true
params:
  m1_kg: 9603.172657830653
  L_m: 0.5334770226345661
  H_m: -0.00538456027091283
  c1_1ps: 0.6504767656738779
  I0_kgm2: 0.0
  d1_1prad: 0.0
  kb1_1prad: 0.0
  wb1_radps: 0.0
  kh_1prad2: 3.803491241054604e-18
