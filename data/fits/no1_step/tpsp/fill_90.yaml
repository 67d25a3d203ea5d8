# tpsp fitted to no1_step at fill 0.9 by slosh-cosim fit (2026-12-13T23:06:56+00:00)
# use it as a fluid backend: fluid: {backend: tpsp, params_file: <this file>}
kind: tpsp
fill: 0.9
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.028027152700430148
default_loss: 0.6116205635904706
restart_losses:
- 0.028027152704557377
- 0.02802715270429179
- 0.028027152700430148
- 0.028027152704760035
- 0.04085072268632329
- 0.047070955189920806
- 0.028027152704287968
- 0.028027152704801224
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
  - f90_step_a1
  - f90_step_a2
  - f90_step_a3
  - f90_step_a4
  - f90_step_a5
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
  m1_kg: 5782.884252904395
  m2_kg: 6629.972209479476
  ap_m: 0.16648450354441183
  bp_m: 0.08817450454628833
  L2_m: 0.5311874270805993
  H2_m: -0.011880832527971674
  zc_m: -0.20704891772687192
  c1_1ps: 1.4999999999999998
  c2_1ps: 0.4216034953786117
  I0_kgm2: 0.0
