# sp fitted to no1_step at fill 0.6 by slosh-cosim fit (2026-12-13T22:17:03+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.6
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.17042970939414925
default_loss: 0.36259288743823775
restart_losses:
- 0.1704297093942641
- 0.17042970939414925
- 0.17042970939426477
- 0.17042970939425267
- 0.17042970939425606
- 0.1704297093941736
- 0.17042970939426488
- 0.1704297093942462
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
  m1_kg: 14126.21043734012
  L_m: 0.9056438373029029
  H_m: 0.20399231851206523
  c1_1ps: 0.15310694536287034
  I0_kgm2: 0.0
