# tpsp fitted to no1_step at fill 0.5 by slosh-cosim fit (2026-12-13T22:49:33+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.06804475907903709
default_loss: 0.7687187482541651
restart_losses:
- 0.06804475908700298
- 0.08083715417943736
- 0.06804475907923585
- 0.08086349665569348
- 0.0680447591056095
- 0.06804475907903709
- 0.06804475909476893
- 0.06804475910235913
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
  m1_kg: 8441.098578424924
  m2_kg: 4533.743651019787
  ap_m: 0.8620257706429647
  bp_m: 0.7037086986983792
  L2_m: 1.0555335749761314
  H2_m: 0.2371675183076738
  zc_m: 0.006224304298871468
  c1_1ps: 0.0630174866154511
  c2_1ps: 0.10992938023390224
  I0_kgm2: 0.0
