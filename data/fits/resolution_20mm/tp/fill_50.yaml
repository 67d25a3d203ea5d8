# tp fitted to resolution_20mm at fill 0.5 by slosh-cosim fit (2026-12-13T23:44:39+00:00)
# use it as a fluid backend: fluid: {backend: tp, params_file: <this file>}
kind: tp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.0937644296307012
default_loss: 0.7094217529523429
restart_losses:
- 0.0937644296603047
- 0.09376442963603766
- 0.0937644296307012
- 0.0937644296602858
- 0.09376442963448926
- 0.09376442966027296
- 0.09376442966027915
- 0.09376442966028986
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
  m1_kg: 13048.21051089054
  ap_m: 0.8838738980400311
  bp_m: 0.7447551188244753
  zc_m: 0.009809965046301813
  c1_1ps: 0.08948849495807325
  I0_kgm2: 0.0
