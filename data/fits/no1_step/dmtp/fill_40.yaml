# dmtp fitted to no1_step at fill 0.4 by slosh-cosim fit (2026-12-13T23:12:12+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.4
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.0395329590089004
default_loss: 0.7830914633052577
restart_losses:
- 0.0395329590089004
- 0.04005160972582331
- 0.04005160967977995
- 0.04005160968237985
- 0.04005160969002987
- 0.04005160972558591
- 0.04005160972580132
- 0.040051609725714914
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
  m1_kg: 5728.427546329876
  m2_kg: 6948.433472944323
  ap_m: 0.46578743090703756
  bp_m: 0.3126286736493728
  r_m: 0.6688866833387253
  zc_m: 0.08151535698809816
  c1_1ps: 0.09397920593599952
  c2_1ps: 1.0166055025690441
  I0_kgm2: 0.0
