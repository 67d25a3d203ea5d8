# tp fitted to no1_step at fill 0.4 by slosh-cosim fit (2026-12-13T22:20:35+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.4
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.07932249252853937
default_loss: 0.8621984685188209
restart_losses:
- 0.07932249252853937
- 0.07932249253587971
- 0.07932249254179591
- 0.07932249253761811
- 0.07932249253861398
- 0.07932249253048711
- 0.07932249254199236
- 0.07932249255007134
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
  m1_kg: 11366.332508345271
  ap_m: 0.9687337846245324
  bp_m: 0.8006715218842957
  zc_m: 0.03378703223027163
  c1_1ps: 0.10173572423963699
  I0_kgm2: 0.0
