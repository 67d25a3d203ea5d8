# tpsp fitted to no2_sine at fill 0.4 by slosh-cosim fit (2026-12-22T03:10:30+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.4
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 5.8117568327632565
default_loss: 68.91647153088749
restart_losses:
- 5.900903193593295
- 5.8117568327632565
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
  - f40_sine_a1_T10
  - f40_sine_a2_T10
  - f40_sine_a3_T10
  - f40_sine_a4_T10
  - f40_sine_a5_T10
  - f40_sine_a1_T8
  - f40_sine_a2_T8
  - f40_sine_a3_T8
  - f40_sine_a4_T8
  - f40_sine_a5_T8
  - f40_sine_a1_T6
  - f40_sine_a2_T6
  - f40_sine_a3_T6
  - f40_sine_a4_T6
  - f40_sine_a5_T6
  - f40_sine_a1_T4
  - f40_sine_a2_T4
  - f40_sine_a3_T4
  - f40_sine_a4_T4
  - f40_sine_a5_T4
  - f40_sine_a1_T2
  - f40_sine_a2_T2
  - f40_sine_a3_T2
  - f40_sine_a4_T2
  - f40_sine_a5_T2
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
  m1_kg: 6572.715744220219
  m2_kg: 5694.903386567774
  ap_m: 1.059348681074834
  bp_m: 0.8999999999999999
  L2_m: 0.8598062374266481
  H2_m: 0.3183439420886126
  zc_m: 1.1050856453188674e-16
  c1_1ps: 0.3716036181854962
  c2_1ps: 1.4999999999994358
  I0_kgm2: 0.0
  d1_1prad: 0.0
  d2_1prad: 0.0
