# sp fitted to no1_step at fill 0.25 by slosh-cosim fit (2026-12-13T22:14:27+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.45343708279515116
default_loss: 0.9858723197974045
restart_losses:
- 0.45343708279517214
- 0.45343708279517014
- 0.4534370827951736
- 0.4534370827951632
- 0.4534370827951668
- 0.4534370827951744
- 0.45343708279515116
- 0.45343708279515504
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
  - f25_step_a1
  - f25_step_a2
  - f25_step_a3
  - f25_step_a4
  - f25_step_a5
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
params:
  m1_kg: 7996.515309648399
  L_m: 1.2585602473785784
  H_m: 0.4465005088619457
  c1_1ps: 0.17388729872046663
  I0_kgm2: 0.0
