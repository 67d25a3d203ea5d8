# tpsp fitted to no1_step at fill 0.6 by slosh-cosim fit (2026-12-13T22:56:52+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.6
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.06903301253506883
default_loss: 0.6587996426642507
restart_losses:
- 0.0690330125752595
- 0.0690330125478774
- 0.06903301255918502
- 0.06903301254583463
- 0.06903301257542234
- 0.0837945483460524
- 0.06903301257473658
- 0.06903301253506883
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
  - f60_step_a1
  - f60_step_a2
  - f60_step_a3
  - f60_step_a4
  - f60_step_a5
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
  m1_kg: 7085.687070838323
  m2_kg: 6842.794793617966
  ap_m: 0.7662215445475941
  bp_m: 0.6212494452778531
  L2_m: 0.9426432656727347
  H2_m: 0.17349413715641437
  zc_m: -0.018182755494221138
  c1_1ps: 0.056333313837033806
  c2_1ps: 0.12274588354716083
  I0_kgm2: 0.0
