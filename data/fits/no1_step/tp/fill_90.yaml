# tp fitted to no1_step at fill 0.9 by slosh-cosim fit (2026-12-13T22:26:36+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.9
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.05768590470137293
default_loss: 0.689888903634269
restart_losses:
- 0.0576859047126199
- 0.05768590471262694
- 0.057685904712636196
- 0.05768590470221309
- 0.05768590471263635
- 0.057685904712612736
- 0.05768590470137293
- 0.057685904712613825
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
  - f90_step_a1
  - f90_step_a2
  - f90_step_a3
  - f90_step_a4
  - f90_step_a5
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
  m1_kg: 9507.857068249043
  ap_m: 0.4712633947221743
  bp_m: 0.4023317662992061
  zc_m: -0.12443838276370177
  c1_1ps: 0.7443435549207719
  I0_kgm2: 0.0
