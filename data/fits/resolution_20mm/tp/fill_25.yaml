# tp fitted to resolution_20mm at fill 0.25 by slosh-cosim fit (2026-12-13T23:44:18+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.0647692173402948
default_loss: 0.7016868240851448
restart_losses:
- 0.06476921734571522
- 0.06476921734507904
- 0.06476921734887385
- 0.0647692173488627
- 0.0647692173402948
- 0.06476921734886468
- 0.06476921734399986
- 0.06476921734719285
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
  m1_kg: 7903.634525409827
  ap_m: 1.0591931825392065
  bp_m: 0.8400693359458484
  zc_m: 0.024117756520883785
  c1_1ps: 0.06912461833807428
  I0_kgm2: 0.0
