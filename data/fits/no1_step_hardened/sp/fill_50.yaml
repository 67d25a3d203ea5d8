# sp fitted to no1_step at fill 0.5 by slosh-cosim fit (2026-12-22T14:15:12+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.1379817304364306
default_loss: 0.5673550301059825
restart_losses:
- 0.13798173043756787
- 0.13798173043760237
- 0.13798173043756448
- 0.13798173043756823
- 0.13798173043654266
- 0.13798173043758666
- 0.13798173043677286
- 0.1379817304364306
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
  - f50_step_a1
  - f50_step_a2
  - f50_step_a3
  - f50_step_a4
  - f50_step_a5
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
  m1_kg: 12647.184718124661
  L_m: 1.0465980038371276
  H_m: 0.3090128959599502
  c1_1ps: 0.10970949320115173
  I0_kgm2: 0.0
  d1_1prad: 0.0
  kb1_1prad: 0.0
  wb1_radps: 0.0
  kh_1prad2: 1.933212040031146
