# tpsp fitted to resolution_20mm at fill 0.25 by slosh-cosim fit (2026-12-13T23:50:04+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.25
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.05086250104234326
default_loss: 0.6976327766158955
restart_losses:
- 0.05086250104259567
- 0.06298479685737655
- 0.050862501042361744
- 0.05086250104268963
- 0.0508625010447524
- 0.05086250104234326
- 0.05086250104375103
- 0.050862501043975696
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
  m1_kg: 6641.013374784218
  m2_kg: 1251.4789496334588
  ap_m: 1.0442575210213667
  bp_m: 0.8178957654992025
  L2_m: 1.3298697596636375
  H2_m: 0.4307697596636376
  zc_m: 0.014168130220652539
  c1_1ps: 0.04507208299150933
  c2_1ps: 0.06675003364654832
  I0_kgm2: 0.0
