# tp fitted to no1_step at fill 0.25 by slosh-cosim fit (2026-12-13T22:19:25+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.06201041287002838
default_loss: 0.9688975818875005
restart_losses:
- 0.062010412879269484
- 0.06201041287322908
- 0.06201041287002838
- 0.06201041287928212
- 0.06201041287927063
- 0.06201041287927371
- 0.062010412872677244
- 0.062010412873310584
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
  m1_kg: 7808.590838114973
  ap_m: 1.080928642394743
  bp_m: 0.8560429641758678
  zc_m: 0.040087806010856056
  c1_1ps: 0.1047615299158395
  I0_kgm2: 0.0
