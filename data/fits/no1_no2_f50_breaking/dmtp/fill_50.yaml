# dmtp fitted to no1_step+no2_sine at fill 0.5 by slosh-cosim fit (2026-12-22T11:59:08+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.9743550639804582
default_loss: 10.168094381230716
restart_losses:
- 0.9743550639804582
- 0.9743564703670522
- 0.9743567898120828
- 1.1532609421195994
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
  damping: breaking
  weights: no1_step=10,no2_sine=1
params:
  m1_kg: 11622.684053997029
  m2_kg: 2448.351462909092
  ap_m: 0.6927834027120532
  bp_m: 0.5446154420457853
  r_m: 0.5856295767855095
  zc_m: -0.01112289278926038
  c1_1ps: 1.759698140381016e-18
  c2_1ps: 0.40549121600886384
  I0_kgm2: 0.0
  d1_1prad: 4.3918558573339934e-13
  d2_1prad: 4.9533612153583485e-08
  kb1_1prad: 0.6372469146832963
  wb1_radps: 0.7165669046209276
  kb2_1prad: 0.8546833007995265
  wb2_radps: 3.9033276899965785
