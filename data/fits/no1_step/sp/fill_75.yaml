# sp fitted to no1_step at fill 0.75 by slosh-cosim fit (2026-12-13T22:17:48+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.75
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.09757686594934913
default_loss: 0.19586576509110076
restart_losses:
- 0.0975768659496966
- 0.09757686594976127
- 0.09757686594974245
- 0.0975768659498011
- 0.09757686594934913
- 0.09757686594971494
- 0.09757686594952562
- 0.09757686594948237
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
params:
  m1_kg: 13741.317483044755
  L_m: 0.7425434292689249
  H_m: 0.10751102122757428
  c1_1ps: 0.225016246238565
  I0_kgm2: 0.0
