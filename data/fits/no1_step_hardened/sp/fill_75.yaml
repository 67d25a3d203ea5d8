# sp fitted to no1_step at fill 0.75 by slosh-cosim fit (2026-12-22T14:16:03+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.75
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.09512265100526032
default_loss: 0.2388419106474493
restart_losses:
- 0.09512265100586982
- 0.09512265100584757
- 0.09512265100574477
- 0.09512265100537594
- 0.0951226510058589
- 0.09512265100540235
- 0.09512265100602343
- 0.09512265100526032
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
  - f75_step_a1
  - f75_step_a2
  - f75_step_a3
  - f75_step_a4
  - f75_step_a5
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
  m1_kg: 13602.871870894845
  L_m: 0.7500058973333084
  H_m: 0.11694685947124617
  c1_1ps: 0.21971121179593484
  I0_kgm2: 0.0
  d1_1prad: 0.0
  kb1_1prad: 0.0
  wb1_radps: 0.0
  kh_1prad2: 0.640292617082986
