# dmtp fitted to no2_sine at fill 0.9 by slosh-cosim fit (2026-12-18T02:37:02+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.9
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 3.273123181232495
default_loss: 13.89327232397914
restart_losses:
- 3.273123181426231
- 3.273123181232495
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
  m1_kg: 14491.40828539298
  m2_kg: 1566.9440262244373
  ap_m: 0.15811897581570422
  bp_m: 0.10364831120147441
  r_m: 0.9097608407866221
  zc_m: -0.09409836754129954
  c1_1ps: 1.3158188042969852
  c2_1ps: 1.417862804311169
  I0_kgm2: 0.0
  d1_1prad: 0.0
  d2_1prad: 0.0
