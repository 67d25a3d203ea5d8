# sp fitted to no1_step at fill 0.4 by slosh-cosim fit (2026-12-22T14:14:45+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.4
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.14814451175840176
default_loss: 0.7626792035961598
restart_losses:
- 0.1481445117602988
- 0.14814451176036186
- 0.14814451175840176
- 0.1481445117603053
- 0.14814451175840676
- 0.1481445117605033
- 0.14814451176029764
- 0.1481445117607893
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
  - f40_step_a1
  - f40_step_a2
  - f40_step_a3
  - f40_step_a4
  - f40_step_a5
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
  m1_kg: 10927.654791900535
  L_m: 1.1613185975982536
  H_m: 0.3885956755801213
  c1_1ps: 0.09452833776167392
  I0_kgm2: 0.0
  d1_1prad: 0.0
  kb1_1prad: 0.0
  wb1_radps: 0.0
  kh_1prad2: 2.3370775936905894
