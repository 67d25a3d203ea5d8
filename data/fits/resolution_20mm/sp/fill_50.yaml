# sp fitted to resolution_20mm at fill 0.5 by slosh-cosim fit (2026-12-13T23:43:57+00:00)
# use it as a fluid backend: fluid: {backend: sp, params_file: <this file>}
kind: sp
fill: 0.5
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.27979468684346365
default_loss: 0.690903333596559
restart_losses:
- 0.2797946868434911
- 0.27979468684347875
- 0.27979468684346365
- 0.27979468684351055
- 0.27979468684349096
- 0.2797946868434868
- 0.2797946868434913
- 0.27979468684351005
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
  m1_kg: 13264.278896165084
  L_m: 0.991519370589928
  H_m: 0.2550716646496809
  c1_1ps: 0.13469205246199215
  I0_kgm2: 0.0
