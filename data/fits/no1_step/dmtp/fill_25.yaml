# dmtp fitted to no1_step at fill 0.25 by slosh-cosim fit (2026-12-13T23:09:35+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.022404234237402232
default_loss: 1.0460571336003164
restart_losses:
- 0.022570493802305983
- 0.022711828098855035
- 0.02253132741461019
- 0.022614008713044594
- 0.022484536995554374
- 0.022404234237402232
- 0.022564659215046814
- 0.0227350242356607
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
  m1_kg: 1486.4611260090494
  m2_kg: 6589.106466028836
  ap_m: 0.5195983928962712
  bp_m: 0.33761889935718714
  r_m: 0.6466780336584222
  zc_m: 0.11102452092831107
  c1_1ps: 0.21650966217380269
  c2_1ps: 1.1866975013691723
  I0_kgm2: 0.0
