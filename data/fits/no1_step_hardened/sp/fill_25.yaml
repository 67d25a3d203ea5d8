# sp fitted to no1_step at fill 0.25 by slosh-cosim fit (2026-12-22T14:14:23+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.15771182578392284
default_loss: 0.9951433671738596
restart_losses:
- 0.15771182579105852
- 0.15771182579016796
- 0.15771182578392284
- 0.15771182578937012
- 0.1577118257910421
- 0.15771182579007365
- 0.15771182579020673
- 0.1577118257910633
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
  damping: linear
  weights: case
  hardening: true
params:
  m1_kg: 7420.7525759991395
  L_m: 1.352508274432308
  H_m: 0.5254290757643448
  c1_1ps: 0.09606024096634401
  I0_kgm2: 0.0
  d1_1prad: 0.0
  kb1_1prad: 0.0
  wb1_radps: 0.0
  kh_1prad2: 3.1300252870933636
