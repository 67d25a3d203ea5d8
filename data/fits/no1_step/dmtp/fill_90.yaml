# dmtp fitted to no1_step at fill 0.9 by slosh-cosim fit (2026-12-13T23:23:02+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.9
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.040173499900577635
default_loss: 0.41214482139416375
restart_losses:
- 0.04017349992563716
- 0.040173499900577635
- 0.0401734999068658
- 0.040173499900581174
- 0.040173499900589826
- 0.04017349992885508
- 0.04017349991720309
- 0.04017349991480129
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
  m1_kg: 10671.968157419398
  m2_kg: 2605.790938589837
  ap_m: 0.23148552377543238
  bp_m: 0.16677676794658913
  r_m: 0.41289709967073956
  zc_m: -0.14820808694712867
  c1_1ps: 1.0346096539461647
  c2_1ps: 1.0144454700726708
  I0_kgm2: 0.0
