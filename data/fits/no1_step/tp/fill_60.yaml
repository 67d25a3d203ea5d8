# tp fitted to no1_step at fill 0.6 by slosh-cosim fit (2026-12-13T22:23:24+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.6
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.08996088733920686
default_loss: 0.6840685827817782
restart_losses:
- 0.08996088738872768
- 0.08996088733920686
- 0.08996088734230642
- 0.08996088738873133
- 0.08996088738872868
- 0.08996088738874769
- 0.08996088738874167
- 0.08996088738840335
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
params:
  m1_kg: 13970.130263508789
  ap_m: 0.8199568243036405
  bp_m: 0.7125689248435139
  zc_m: 0.01578748596015892
  c1_1ps: 0.12717514746768155
  I0_kgm2: 0.0
