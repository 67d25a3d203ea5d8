# sp fitted to no1_step at fill 0.6 by slosh-cosim fit (2026-12-22T14:15:38+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.6
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.13053368425430895
default_loss: 0.3923662984335255
restart_losses:
- 0.1305336842558232
- 0.13053368425430895
- 0.1305336842558804
- 0.13053368425585882
- 0.13053368425582174
- 0.13053368425631742
- 0.130533684255855
- 0.13053368425582915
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
  - f60_step_a1
  - f60_step_a2
  - f60_step_a3
  - f60_step_a4
  - f60_step_a5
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
  m1_kg: 13692.972681765048
  L_m: 0.933213196974285
  H_m: 0.2314386312940777
  c1_1ps: 0.12653930019163115
  I0_kgm2: 0.0
  d1_1prad: 0.0
  kb1_1prad: 0.0
  wb1_radps: 0.0
  kh_1prad2: 1.4877211485348176
