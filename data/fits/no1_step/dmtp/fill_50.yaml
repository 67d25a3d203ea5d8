# dmtp fitted to no1_step at fill 0.5 by slosh-cosim fit (2026-12-13T23:14:30+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.046637650395094155
default_loss: 0.6487288904374899
restart_losses:
- 0.04663765045888185
- 0.0466376504308767
- 0.046637650422757033
- 0.046637650395094155
- 0.051429841152232716
- 0.05142984113395148
- 0.051429841133654494
- 0.04663765043454572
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
  m1_kg: 7004.365742516361
  m2_kg: 7755.42098576813
  ap_m: 0.42360336195687115
  bp_m: 0.293620759632566
  r_m: 0.6301339293593676
  zc_m: 0.044869470762238114
  c1_1ps: 0.06950329442860426
  c2_1ps: 1.0476440252688173
  I0_kgm2: 0.0
