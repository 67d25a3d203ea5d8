# tpsp fitted to no2_sine at fill 0.25 by slosh-cosim fit (2026-12-22T03:01:30+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 5.0172240972380076
default_loss: 58.07198284996044
restart_losses:
- 5.319092613321645
- 5.0172240972380076
dataset:
  name: no2_sine
  path: data/no2_sine.h5
  created: '2026-12-13T23:01:58+00:00'
  fluid:
    backend: openfoam
    cell_size_m: 0.04
    n_procs: 1
    timeout_s: 300
    write_interval_s: 10.0
    max_time_s: 30
    keep_case: false
  cases:
  - f25_sine_a1_T10
  - f25_sine_a2_T10
  - f25_sine_a3_T10
  - f25_sine_a4_T10
  - f25_sine_a5_T10
  - f25_sine_a1_T8
  - f25_sine_a2_T8
  - f25_sine_a3_T8
  - f25_sine_a4_T8
  - f25_sine_a5_T8
  - f25_sine_a1_T6
  - f25_sine_a2_T6
  - f25_sine_a3_T6
  - f25_sine_a4_T6
  - f25_sine_a5_T6
  - f25_sine_a1_T4
  - f25_sine_a2_T4
  - f25_sine_a3_T4
  - f25_sine_a4_T4
  - f25_sine_a5_T4
  - f25_sine_a1_T2
  - f25_sine_a2_T2
  - f25_sine_a3_T2
  - f25_sine_a4_T2
  - f25_sine_a5_T2
settings:
  restarts: 2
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
params:
  m1_kg: 3953.738288871276
  m2_kg: 3791.014450007481
  ap_m: 0.9631518810057039
  bp_m: 0.6944978429405017
  L2_m: 1.3383956462713709
  H2_m: 0.43929564627137097
  zc_m: -0.06909316831533024
  c1_1ps: 0.7796004442815463
  c2_1ps: 0.17961990026891403
  I0_kgm2: 0.0
  d1_1prad: 0.0
  d2_1prad: 0.0
