# dmtp fitted to no1_step+no2_sine at fill 0.5 by slosh-cosim fit (2026-12-25T12:53:11+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.8525922400844232
default_loss: 9.595544574343185
restart_losses:
- 0.8525922400844232
- 0.8525922400844232
dataset:
  name: no1_step+no2_sine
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
  merged_from:
  - path: data/no1_step.h5
    name: no1_step
    created: '2026-12-13T22:05:15+00:00'
    fluid:
      backend: openfoam
      cell_size_m: 0.04
      n_procs: 1
      timeout_s: 300
      write_interval_s: 10.0
      max_time_s: 30
      keep_case: false
  - path: data/no2_sine.h5
    name: no2_sine
    created: '2026-12-13T23:01:58+00:00'
    fluid:
      backend: openfoam
      cell_size_m: 0.04
      n_procs: 1
      timeout_s: 300
      write_interval_s: 10.0
      max_time_s: 30
      keep_case: false
settings:
  restarts: 2
  seed: 0
  popsize: 10
  maxiter: 25
  tol: 0.0001
  mutation:
  - 0.5
  - 1.0
  recombination: 0.7
  polish: true
  nsub: 2
  damping: memory
  weights: no1_step=11,no2_sine=1
  hardening: false
  start: data/fits/no1_no2_f50_breaking
params:
  m1_kg: 11941.480784377092
  m2_kg: 2035.4778263331036
  ap_m: 0.7153843824398706
  bp_m: 0.5665326950579167
  r_m: 0.5913296428152558
  zc_m: -0.006766108162556767
  c1_1ps: 3.013282325925302e-39
  c2_1ps: 0.3803754594683149
  I0_kgm2: 0.0
  d1_1prad: 6.166652039838298e-38
  d2_1prad: 7.553581883888183e-41
  kb1_1prad: 0.3162533544615391
  wb1_radps: 0.6024673560159739
  kb2_1prad: 0.5400115934418185
  wb2_radps: 3.9999999999999996
  kh_1prad2: 0.0
  km1_s: 1.8692631200001486
  km2_s: 0.009561077536881055
  wm_radps: 1.0512819727967393
  tm_s: 2.244722204437401
