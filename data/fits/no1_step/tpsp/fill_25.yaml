# tpsp fitted to no1_step at fill 0.25 by slosh-cosim fit (2026-12-13T22:35:41+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.045850971048297925
default_loss: 0.9636510399830814
restart_losses:
- 0.045850971052396626
- 0.045850971048297925
- 0.04585097105149225
- 0.04585097105253079
- 0.04585097105054442
- 0.04585097104989248
- 0.045850971051367415
- 0.06021395380907164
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
  m1_kg: 6316.266607326572
  m2_kg: 1483.0550967068345
  ap_m: 1.058930220607777
  bp_m: 0.8227393340886361
  L2_m: 1.3567971088403719
  H2_m: 0.45769710884037196
  zc_m: 0.022263307122984504
  c1_1ps: 0.07735826426093151
  c2_1ps: 0.08793473660344804
  I0_kgm2: 0.0
