# tp fitted to no1_step at fill 0.75 by slosh-cosim fit (2026-12-13T22:24:59+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.75
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.0748689066905015
default_loss: 0.5237404976741544
restart_losses:
- 0.07486890671764557
- 0.07486890671766182
- 0.07486890671767618
- 0.0748689066905015
- 0.07486890671764991
- 0.07486890670801251
- 0.0748689067177399
- 0.07486890670113408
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
  m1_kg: 13635.006735643005
  ap_m: 0.6836118347798826
  bp_m: 0.6111048447997833
  zc_m: -0.01738473098366836
  c1_1ps: 0.21591126286947807
  I0_kgm2: 0.0
