# tpsp fitted to no1_step at fill 0.75 by slosh-cosim fit (2026-12-13T23:02:40+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.75
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.05398994686205919
default_loss: 0.4778513230926043
restart_losses:
- 0.06435343118360719
- 0.06178750784152623
- 0.06328003096021156
- 0.06321718059309032
- 0.05398994686205919
- 0.07177997335851517
- 0.061787507841536596
- 0.05398994686416699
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
  m1_kg: 4147.746208508323
  m2_kg: 10808.49277874208
  ap_m: 0.2558170513597268
  bp_m: 0.09864692465869648
  L2_m: 0.7450161517566378
  H2_m: 0.11188988359156504
  zc_m: -0.30460123135725264
  c1_1ps: 1.4999999999999998
  c2_1ps: 0.14572845567298648
  I0_kgm2: 0.0
