# dmtp fitted to resolution_20mm at fill 0.25 by slosh-cosim fit (2026-12-13T23:46:21+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.02643007740615431
default_loss: 0.7429256159390987
restart_losses:
- 0.026459540570481006
- 0.02680117390764393
- 0.02671205045600887
- 0.02735183502455261
- 0.027224428826138656
- 0.027858052957021207
- 0.02647733878582749
- 0.02643007740615431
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
  - f25_step_a1
  - f25_step_a2
  - f25_step_a3
  - f25_step_a4
  - f25_step_a5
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
  m1_kg: 1542.4053042551332
  m2_kg: 6615.411786905485
  ap_m: 0.5284257017554358
  bp_m: 0.3475023041771344
  r_m: 0.6129538085377393
  zc_m: 0.08297747101545834
  c1_1ps: 0.16203286179468546
  c2_1ps: 1.0676832397892326
  I0_kgm2: 0.0
