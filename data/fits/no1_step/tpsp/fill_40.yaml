# tpsp fitted to no1_step at fill 0.4 by slosh-cosim fit (2026-12-13T22:41:47+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.4
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.0610544564605661
default_loss: 0.8492063599343957
restart_losses:
- 0.06105445646076186
- 0.06105445646066601
- 0.06105445646063882
- 0.06105445646070893
- 0.06105445646061407
- 0.061054456460954504
- 0.061054456461150354
- 0.0610544564605661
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
  m1_kg: 8204.095064762636
  m2_kg: 3113.65354709416
  ap_m: 0.9424630507472163
  bp_m: 0.7596569966659461
  L2_m: 1.1741644158559663
  H2_m: 0.3073511635835493
  zc_m: 0.020380516820063737
  c1_1ps: 0.057056642465122466
  c2_1ps: 0.10324685716074791
  I0_kgm2: 0.0
