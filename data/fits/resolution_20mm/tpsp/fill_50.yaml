# tpsp fitted to resolution_20mm at fill 0.5 by slosh-cosim fit (2026-12-13T23:51:42+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.0742808829668787
default_loss: 0.6944646425367549
restart_losses:
- 0.07428088297448066
- 0.07428088299064452
- 0.07428088299097298
- 0.08930508210591105
- 0.07428088297656332
- 0.07428088298972166
- 0.0742808829668787
- 0.07428088298308114
dataset:
  name: resolution_20mm
  path: data/resolution_20mm.h5
  created: '2026-12-13T23:43:01+00:00'
  fluid:
    backend: openfoam
    cell_size_m: 0.02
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
  m1_kg: 8723.286597614842
  m2_kg: 4284.144893386027
  ap_m: 0.8525428458252805
  bp_m: 0.6920335906440138
  L2_m: 1.0432551638994192
  H2_m: 0.21934315478861632
  zc_m: -0.00926129914022107
  c1_1ps: 0.04563320343325543
  c2_1ps: 0.08265241880990683
  I0_kgm2: 0.0
