# tp fitted to no1_step at fill 0.5 by slosh-cosim fit (2026-12-13T22:21:37+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.08468920898310033
default_loss: 0.7869663647427425
restart_losses:
- 0.0846892090083603
- 0.08468920898739064
- 0.08468920898330183
- 0.08468920898464745
- 0.08468920898310033
- 0.08468920900835503
- 0.08468920898371574
- 0.084689209008368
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
  m1_kg: 13025.778878608078
  ap_m: 0.8972059583085191
  bp_m: 0.7622601774365911
  zc_m: 0.02951236281184673
  c1_1ps: 0.11286303663341027
  I0_kgm2: 0.0
