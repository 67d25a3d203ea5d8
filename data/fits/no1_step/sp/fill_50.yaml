# sp fitted to no1_step at fill 0.5 by slosh-cosim fit (2026-12-13T22:16:06+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.23112522078741077
default_loss: 0.5420746267380598
restart_losses:
- 0.23112522078742717
- 0.23112522078741385
- 0.23112522078741307
- 0.23112522078741238
- 0.23112522078741665
- 0.23112522078741915
- 0.23112522078741077
- 0.23112522078741993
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
params:
  m1_kg: 13245.997854320789
  L_m: 1.0013116209383355
  H_m: 0.26777890538066695
  c1_1ps: 0.15322914866424409
  I0_kgm2: 0.0
