# sp fitted to resolution_20mm at fill 0.25 by slosh-cosim fit (2026-12-13T23:43:45+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.5746269642757552
default_loss: 1.3969452074495503
restart_losses:
- 0.5746269642757998
- 0.5746269642758041
- 0.5746269642758295
- 0.5746269642757943
- 0.5746269642757951
- 0.5746269642757552
- 0.5746269642757809
- 0.574626964275795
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
  m1_kg: 8077.019013546329
  L_m: 1.2281189948508828
  H_m: 0.419667499281573
  c1_1ps: 0.14517045975978843
  I0_kgm2: 0.0
