# tp fitted to no2_sine at fill 0.6 by slosh-cosim fit (2026-12-18T01:32:01+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.6
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 10.61833876409348
default_loss: 90.3905021627389
restart_losses:
- 10.618533191117857
- 10.618514300279225
- 10.61833876409348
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
  - f60_sine_a1_T10
  - f60_sine_a2_T10
  - f60_sine_a3_T10
  - f60_sine_a4_T10
  - f60_sine_a5_T10
  - f60_sine_a1_T8
  - f60_sine_a2_T8
  - f60_sine_a3_T8
  - f60_sine_a4_T8
  - f60_sine_a5_T8
  - f60_sine_a1_T6
  - f60_sine_a2_T6
  - f60_sine_a3_T6
  - f60_sine_a4_T6
  - f60_sine_a5_T6
  - f60_sine_a1_T4
  - f60_sine_a2_T4
  - f60_sine_a3_T4
  - f60_sine_a4_T4
  - f60_sine_a5_T4
  - f60_sine_a1_T2
  - f60_sine_a2_T2
  - f60_sine_a3_T2
  - f60_sine_a4_T2
  - f60_sine_a5_T2
settings:
  restarts: 3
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
  m1_kg: 17815.46975899031
  ap_m: 0.5232787502385264
  bp_m: 0.36864494093001815
  zc_m: -0.2984295608900898
  c1_1ps: 1.4998728631109508
  I0_kgm2: 0.0
  d1_1prad: 0.0
