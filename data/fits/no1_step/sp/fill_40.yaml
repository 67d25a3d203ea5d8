# sp fitted to no1_step at fill 0.4 by slosh-cosim fit (2026-12-13T22:15:17+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.4
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.3170075981566481
default_loss: 0.742474726504238
restart_losses:
- 0.3170075981566836
- 0.31700759815666163
- 0.3170075981566836
- 0.3170075981566586
- 0.31700759815668283
- 0.3170075981566481
- 0.31700759815666163
- 0.3170075981566489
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
params:
  m1_kg: 11559.057330648777
  L_m: 1.0990817859067907
  H_m: 0.3320350672346801
  c1_1ps: 0.14579241437909596
  I0_kgm2: 0.0
