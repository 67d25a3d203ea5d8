# tpsp fitted to no2_sine at fill 0.9 by slosh-cosim fit (2026-12-22T03:38:20+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.9
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 3.284097322087454
default_loss: 15.5446012872825
restart_losses:
- 3.3875302812892185
- 3.284097322087454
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
  - f90_sine_a1_T10
  - f90_sine_a2_T10
  - f90_sine_a3_T10
  - f90_sine_a4_T10
  - f90_sine_a5_T10
  - f90_sine_a1_T8
  - f90_sine_a2_T8
  - f90_sine_a3_T8
  - f90_sine_a4_T8
  - f90_sine_a5_T8
  - f90_sine_a1_T6
  - f90_sine_a2_T6
  - f90_sine_a3_T6
  - f90_sine_a4_T6
  - f90_sine_a5_T6
  - f90_sine_a1_T4
  - f90_sine_a2_T4
  - f90_sine_a3_T4
  - f90_sine_a4_T4
  - f90_sine_a5_T4
  - f90_sine_a1_T2
  - f90_sine_a2_T2
  - f90_sine_a3_T2
  - f90_sine_a4_T2
  - f90_sine_a5_T2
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
  m1_kg: 2257.601024304806
  m2_kg: 21485.203883483904
  ap_m: 0.7907888788337206
  bp_m: 0.665603721390456
  L2_m: 0.14198158571067832
  H2_m: -0.06532311492280343
  zc_m: -0.2188701208399924
  c1_1ps: 1.3011694869061223
  c2_1ps: 1.4999999999999998
  I0_kgm2: 0.0
  d1_1prad: 0.0
  d2_1prad: 0.0
