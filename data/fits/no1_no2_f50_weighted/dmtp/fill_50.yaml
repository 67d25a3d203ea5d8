# dmtp fitted to no1_step+no2_sine at fill 0.5 by slosh-cosim fit (2026-12-17T23:18:47+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 3.467388867141808
default_loss: 41.08578395551481
restart_losses:
- 3.467388867141808
- 3.467388867144833
- 3.4673888671423936
- 3.467388867144985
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
  restarts: 4
  seed: 0
  popsize: 10
  maxiter: 100
  tol: 0.0001
  mutation:
  - 0.5
  - 1.0
  recombination: 0.7
  polish: true
  nsub: 2
  damping: quadratic
  weights: dataset
params:
  m1_kg: 11131.74013685848
  m2_kg: 3581.71024019755
  ap_m: 0.5972791999846241
  bp_m: 0.4649572596491634
  r_m: 0.6801652668764031
  zc_m: 0.0036534952062996957
  c1_1ps: 1.014421920284689e-46
  c2_1ps: 5.2839265190311254e-30
  I0_kgm2: 0.0
  d1_1prad: 0.36883821374319814
  d2_1prad: 0.31362193868755944
