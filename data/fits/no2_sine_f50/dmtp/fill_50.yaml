# dmtp fitted to no2_sine at fill 0.5 by slosh-cosim fit (2026-12-14T00:08:37+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 6.874790565574777
default_loss: 72.14543127464204
restart_losses:
- 6.8748910948420425
- 11.6431343707725
- 6.876552865510227
- 6.874790565574777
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
  restarts: 4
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
  m1_kg: 10120.227772807257
  m2_kg: 4998.755722575964
  ap_m: 0.33576145718965067
  bp_m: 0.2109616744652077
  r_m: 0.9867979864634265
  zc_m: 0.2979293646790758
  c1_1ps: 0.4771824938039955
  c2_1ps: 1.1656212654832336
  I0_kgm2: 0.0
