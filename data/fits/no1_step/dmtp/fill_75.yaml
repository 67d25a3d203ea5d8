# dmtp fitted to no1_step at fill 0.75 by slosh-cosim fit (2026-12-13T23:20:19+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.75
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.05444840960375687
default_loss: 0.33297793514307167
restart_losses:
- 0.05444840960382207
- 0.0544484096037713
- 0.054448409603766616
- 0.05444840960378519
- 0.05444840960384947
- 0.05444840960377083
- 0.0544484096037605
- 0.05444840960375687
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
  m1_kg: 7645.724876431564
  m2_kg: 8104.27623841217
  ap_m: 0.30767200520498306
  bp_m: 0.22324759257564605
  r_m: 0.4810352303807574
  zc_m: -0.03450251537184805
  c1_1ps: 0.13620589525473734
  c2_1ps: 1.337712294026261
  I0_kgm2: 0.0
