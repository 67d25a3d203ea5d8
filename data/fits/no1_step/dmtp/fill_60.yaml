# dmtp fitted to no1_step at fill 0.6 by slosh-cosim fit (2026-12-13T23:17:25+00:00)
# use it as a fluid backend: fluid: {backend: dmtp, params_file: <this file>}
kind: dmtp
fill: 0.6
tank:
  a_m: 1.24
  b_m: 0.9
  length_m: 11.0
  density_kgpm3: 1000.0
loss: 0.05342950867609684
default_loss: 0.49248361441058874
restart_losses:
- 0.05342950870056361
- 0.05342950870053956
- 0.05342950867609684
- 0.053429508700553616
- 0.05342950868808017
- 0.05342950867858786
- 0.05342950870056491
- 0.053429508682920485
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
  - f60_step_a1
  - f60_step_a2
  - f60_step_a3
  - f60_step_a4
  - f60_step_a5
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
  m1_kg: 7629.111851636743
  m2_kg: 8320.509195061513
  ap_m: 0.38038790367161207
  bp_m: 0.2704099075152224
  r_m: 0.5775558366103496
  zc_m: 0.01918908340657837
  c1_1ps: 0.06325486417924486
  c2_1ps: 1.2395311961234965
  I0_kgm2: 0.0
