# dmtp fitted to resolution_20mm at fill 0.5 by slosh-cosim fit (2026-12-13T23:48:40+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.050810033902119155
default_loss: 0.5651742690812861
restart_losses:
- 0.05081003402470155
- 0.05482827232909359
- 0.05497274256787923
- 0.050810033902119155
- 0.050810034180956906
- 0.05081003399806349
- 0.050810034032544894
- 0.05482827248004673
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
  m1_kg: 6980.96612994324
  m2_kg: 7759.736662245226
  ap_m: 0.4208358542444118
  bp_m: 0.2890994458657532
  r_m: 0.618937288146172
  zc_m: 0.027612410800235916
  c1_1ps: 0.05142229582933272
  c2_1ps: 1.0257532235570759
  I0_kgm2: 0.0
