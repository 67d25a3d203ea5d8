# tpsp fitted to no2_sine at fill 0.5 by slosh-cosim fit (2026-12-22T03:15:42+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 5.361605744959613
default_loss: 72.00219355133987
restart_losses:
- 5.544295135071838
- 5.361605744959613
dataset:
  name: no2_sine
  path: data/no2_sine.h5
  created: '2026-12-13T23:01:58+00:00'
  fluid:
    backend: openfoam
    cell_size_m: 0.04
    n_procs: 1
    timeout_s: 300
    write_interval_s: 10.0
    max_time_s: 30
    keep_case: false
  cases:
  - f50_sine_a1_T10
  - f50_sine_a2_T10
  - f50_sine_a3_T10
  - f50_sine_a4_T10
  - f50_sine_a5_T10
  - f50_sine_a1_T8
  - f50_sine_a2_T8
  - f50_sine_a3_T8
  - f50_sine_a4_T8
  - f50_sine_a5_T8
  - f50_sine_a1_T6
  - f50_sine_a2_T6
  - f50_sine_a3_T6
  - f50_sine_a4_T6
  - f50_sine_a5_T6
  - f50_sine_a1_T4
  - f50_sine_a2_T4
  - f50_sine_a3_T4
  - f50_sine_a4_T4
  - f50_sine_a5_T4
  - f50_sine_a1_T2
  - f50_sine_a2_T2
  - f50_sine_a3_T2
  - f50_sine_a4_T2
  - f50_sine_a5_T2
settings:
  restarts: 2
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
  damping: linear
  weights: case
params:
  m1_kg: 6958.942483661139
  m2_kg: 7406.70854430927
  ap_m: 0.3999808062272804
  bp_m: 0.23169800654990053
  L2_m: 1.1998776384308953
  H2_m: 0.30077763843089544
  zc_m: -0.006719762113733986
  c1_1ps: 1.4999999999999998
  c2_1ps: 0.6725278735343783
  I0_kgm2: 0.0
  d1_1prad: 0.0
  d2_1prad: 0.0
